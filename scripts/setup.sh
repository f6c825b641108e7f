#!/usr/bin/env bash
# Idempotent set-up from nothing: virtual environment with every pinned dependency
# (requirements.txt), then a colcon build of formation_msgs and mission_manager.
# Each step is skipped when its inputs have not changed since it last succeeded, so a
# second run is a no-op in about a second.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
venv="$root/.venv"
python=${PYTHON:-python3}

stamp_of() { cat "$@" 2>/dev/null | sha256sum | cut -d' ' -f1; }

# 1. Virtual environment with the pinned wheels.
req_stamp=$(stamp_of requirements.txt)
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$venv/.requirements.sha256" 2>/dev/null)" != "$req_stamp" ]; then
  echo "setup: installing pinned dependencies into .venv (about a minute)"
  [ -x "$venv/bin/python" ] || "$python" -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r requirements.txt 2>&1 \
    | grep -v "is ignored: it is neither a file nor a directory" || true
  "$venv/bin/python" -m pip check >/dev/null
  echo "$req_stamp" >"$venv/.requirements.sha256"
fi

# 2. colcon build of both packages (mission_manager with --symlink-install, so edits to the
#    Python sources need no rebuild; only package metadata, interfaces, config and launch do).
build_inputs=$(git ls-files -co --exclude-standard -- formation_msgs package.xml setup.py setup.cfg \
  resource config launch colcon_defaults.yaml 2>/dev/null | sort)
build_stamp=$( (echo "$req_stamp"; for f in $build_inputs; do echo "$f"; cat "$f"; done) | sha256sum | cut -d' ' -f1)
if [ ! -f install/setup.bash ] || [ "$(cat install/.build.sha256 2>/dev/null)" != "$build_stamp" ]; then
  echo "setup: colcon build (formation_msgs, mission_manager)"
  mkdir -p log
  export VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH"
  export AMENT_PREFIX_PATH="$venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
  export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
  "$venv/bin/colcon" --log-base log build --symlink-install \
    --base-paths . formation_msgs \
    --cmake-args -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF \
    --event-handlers console_cohesion- summary+ >log/colcon-build.txt 2>&1 || {
      cat log/colcon-build.txt; echo "setup: colcon build failed (log/colcon-build.txt)" >&2; exit 1; }
  echo "$build_stamp" >install/.build.sha256
fi
# 3. The repository's own DEM (config/terrain.yaml, tests): written, not downloaded.
dem_stamp=$(stamp_of scripts/make_dem.py mission_manager/demo/hills.py mission_manager/core/mission/terrain.py)
if [ ! -f out/dem/hills.tif ] || [ "$(cat out/dem/.hills.sha256 2>/dev/null)" != "$dem_stamp" ]; then
  echo "setup: writing the terrain scenario's DEM (out/dem/hills.tif)"
  mkdir -p out/dem
  PYTHONPATH="$root${PYTHONPATH:+:$PYTHONPATH}" "$venv/bin/python" scripts/make_dem.py out/dem/hills.tif >/dev/null
  echo "$dem_stamp" >out/dem/.hills.sha256
fi
# 4. The package's bytecode, as pip compiles an installed package's: the symlink install runs
#    the sources in place, and an environment with PYTHONDONTWRITEBYTECODE set (some CI images
#    and shells) never caches them, so every node compiled its ~90 modules again at each start
#    (~0.2 s of CPU each; make test starts ~270 nodes). Only the files changed since are compiled.
"$venv/bin/python" -m compileall -q -j 0 mission_manager >/dev/null \
  || echo "setup: could not cache the package's bytecode (a read-only tree?): the nodes start slower" >&2
echo "setup: ready (source scripts/env.sh to use the workspace)"
