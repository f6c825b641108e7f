"""Start the mission_manager nodes with one parameter file (real ROS 2 installs): the four of
the plan and the coverage ledger (coverage_monitor, which needs the poses of the fleet).

ros2 launch mission_manager mission.launch.py [params_file:=/path/to.yaml] [use_sim_time:=true]
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

NODES = ("coverage_planner", "trajectory_optimiser", "distance_computer", "mode_supervisor", "coverage_monitor")


def generate_launch_description() -> LaunchDescription:
    default_params = os.path.join(get_package_share_directory("mission_manager"), "config", "mission.yaml")
    params = LaunchConfiguration("params_file")
    sim_time = LaunchConfiguration("use_sim_time")
    return LaunchDescription(
        [
            DeclareLaunchArgument("params_file", default_value=default_params, description="parameter YAML"),
            DeclareLaunchArgument("use_sim_time", default_value="false", description="follow /clock"),
            *[
                Node(
                    package="mission_manager",
                    executable=name,
                    name=name,
                    parameters=[params, {"use_sim_time": sim_time}],
                    output="screen",
                )
                for name in NODES
            ],
        ]
    )
