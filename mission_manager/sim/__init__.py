"""Fleet simulation for the demo: point-mass quadcopters tracking their setpoints (no rclpy)."""
