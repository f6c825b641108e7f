"""Coverage monitor: what the cameras actually imaged, from poses and the camera model only.

Deliberately independent of the planner: it imports nothing from ``mission_manager.core``.
"""
