"""The ROS-free planning core, in the order of the paper's Fig. 2 pipeline.

camera -> polygon -> coverage -> polynomial -> trajectory -> formation -> modes -> plan.
Nothing here imports rclpy: the nodes in ``mission_manager.nodes`` only convert messages and
parameters to these types and back.
"""
