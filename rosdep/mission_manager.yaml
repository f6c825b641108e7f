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
