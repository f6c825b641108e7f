"""Vehicles over MAVLink (SPEC section 10), without pymavlink or rclpy.

In: setpoints and telemetry in ENU / NED. Out: the frame conversions (``ned``) and the bridge's
per-vehicle rules — when a link is up, when to ask for offboard mode and arming
(``offboard``) — and its battery reports in sensor_msgs/BatteryState's units (``battery``).
"""
