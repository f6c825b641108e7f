#!/usr/bin/env bash
# The README's test command (`make test`): set up from nothing if needed, lint, then every
# test — the fast core tests and the DDS tests that start the nodes as separate processes.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
./scripts/setup.sh
# A domain of this run's own (unless the caller chose one), localhost-only discovery.
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-$(( 10 + ($$ + RANDOM) % 90 ))}
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_HOME="$root/log/ros"
# colcon's setup scripts read unset variables: source them without -u.
set +u
# shellcheck disable=SC1091
source scripts/env.sh
set -u
echo "test: ROS_DOMAIN_ID=$ROS_DOMAIN_ID ROS_AUTOMATIC_DISCOVERY_RANGE=$ROS_AUTOMATIC_DISCOVERY_RANGE"
ruff check .
ruff format --check .
# One worker more than the cores (8 at most): a DDS test waits on discovery and on its wall clock
# part of the time, and a third worker on two cores fills that (7 min 38 s -> 6 min 11 s warm).
cores=$(nproc)
workers=${PYTEST_WORKERS:-$(( cores + 1 < 8 ? cores + 1 : 8 ))}
python -m pytest -p no:cacheprovider -n "$workers" --dist loadfile --no-loadscope-reorder "$@"
