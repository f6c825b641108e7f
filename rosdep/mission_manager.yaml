# rosdep keys for the Python dependencies rosdistro does not list (installed with pip).
# Add once:  echo "yaml file://$PWD/rosdep/mission_manager.yaml" | \
#              sudo tee /etc/ros/rosdep/sources.list.d/50-mission-manager.list && rosdep update
python3-qpsolvers-pip:
  ubuntu:
    pip:
      packages: [qpsolvers]
  debian:
    pip:
      packages: [qpsolvers]
python3-clarabel-pip:
  ubuntu:
    pip:
      packages: [clarabel]
  debian:
    pip:
      packages: [clarabel]
python3-pymap3d-pip:
  ubuntu:
    pip:
      packages: [pymap3d]
  debian:
    pip:
      packages: [pymap3d]
python3-pymavlink:
  ubuntu:
    pip:
      packages: [pymavlink]
  debian:
    pip:
      packages: [pymavlink]
python3-rasterio-pip:
  ubuntu:
    pip:
      packages: [rasterio]
  debian:
    pip:
      packages: [rasterio]
