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
python -m pytest -p no:cacheprovider -n "${PYTEST_WORKERS:-2}" --dist loadfile --no-loadscope-reorder "$@"
