"""A separate process for the interface round-trip test: republishes every formation_msgs
message it receives on echo/<Type>/in to echo/<Type>/out, and answers echo/request_inspection
with a response built from every request field."""

import json
import sys

import rclpy
from rclpy.node import Node

from formation_msgs.msg import FormationOffsets, MissionGeometry, MissionState, PolynomialTrajectory
from formation_msgs.srv import RequestInspection


def answer(request: RequestInspection.Request, response: RequestInspection.Response) -> RequestInspection.Response:
    response.accepted = True
    response.message = json.dumps(
        {
            "center": [request.center.x, request.center.y, request.center.z],
            "length": request.length,
            "agent_ids": list(request.agent_ids),
            "count": request.count,
        }
    )
    response.assigned_ids = [i + 100 for i in request.agent_ids]
    response.altitudes = [request.length, request.center.x]
    response.gsd = [float(request.count), request.center.y]
    return response


def main() -> None:
    rclpy.init(args=sys.argv)
    node = Node("echo")
    for msg_type in (FormationOffsets, MissionGeometry, MissionState, PolynomialTrajectory):
        name = msg_type.__name__
        pub = node.create_publisher(msg_type, f"echo/{name}/out", 10)
        node.create_subscription(msg_type, f"echo/{name}/in", lambda m, p=pub: p.publish(m), 10)
    node.create_service(RequestInspection, "echo/request_inspection", answer)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
