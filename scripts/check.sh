#!/usr/bin/env bash
# `make check`: lint and every core test (no DDS, no processes) on both cores, for use after
# each change; `make test` runs these and the DDS tests.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
./scripts/setup.sh >/dev/null
set +u
# shellcheck disable=SC1091
source scripts/env.sh
set -u
ruff check .
ruff format --check .
python -m pytest -p no:cacheprovider -m "not dds" -n "${PYTEST_WORKERS:-2}" -q "$@"
