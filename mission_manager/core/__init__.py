"""The ROS-free planning core: one package per stage of the paper's Fig. 2 pipeline, data
flowing one way through them (a package imports only those above it in this list).

    mission      what the operator asks: area, holes, camera, fleet, envelope -> MissionGeometry
    coverage     MissionGeometry -> CoveragePlan (lanes, cells, transits, waypoints)
    trajectory   CoveragePlan -> LeaderTrajectory (minimum-jerk sigma(t) within the limits)
    formation    LeaderTrajectory + geometry -> the line's offsets, layouts, inspections, joins
    execution    FlightPlan + commands + poses -> Snapshot (phase, mission time, mode, health)
    planning     parameter values -> MissionConfig -> MissionPlan (the offline pipeline, re-fly)
    vehicle      ENU <-> NED and the MAVLink bridge's per-vehicle rules

Nothing here imports rclpy: the nodes in ``mission_manager.nodes`` only convert messages and
parameters to these types and back (``mission_manager.ros.conversions``).
"""
