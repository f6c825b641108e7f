"""The thin ROS shell: message conversions, QoS profiles and parameter declarations."""
