"""A stand-in vehicle for the closed-loop DDS tests, one process per UAV: it reports
uav_<i>/pose where uav_<i>/setpoint sends it (a perfect tracker), so `kill -9` of this process
is a real stopped pose stream of UAV i.

    python test/pose_echo.py I --ros-args ...
"""

import sys

import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.executors import ExternalShutdownException

from mission_manager.ros.qos import POSES, STREAM


def main() -> None:
    uav = int(sys.argv[1])
    rclpy.init(args=sys.argv)
    node = rclpy.create_node(f"pose_echo_{uav}")
    pub = node.create_publisher(PoseStamped, f"uav_{uav}/pose", POSES)
    node.create_subscription(PoseStamped, f"uav_{uav}/setpoint", pub.publish, STREAM)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
