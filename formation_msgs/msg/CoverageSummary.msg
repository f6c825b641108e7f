# What the cameras have imaged so far (SPEC section 9), from coverage_monitor on
# coverage/summary: measured from uav_<i>/pose and the camera model only, never from the
# planner's state. stamp = pose time of the last pose counted; frame_id = map.
std_msgs/Header header
float64 polygon_area             # area of the surveillance polygon minus its holes (what must be imaged) [m^2]
float64 imaged_fraction          # part of it inside some camera's footprint, in [0, 1]
float64 gap_area                 # unimaged area [m^2]
uint32 gap_count                 # gap polygons of at least monitor.min_gap_area (coverage/gaps)
float64 fraction_at_required_gsd # part imaged at or below required_gsd, in [0, 1]
float64 required_gsd             # the surveillance GSD the area must be imaged at [m/px]
uint64 samples                   # poses counted
bool final                       # the mission has completed and the gaps file is written
# No-fly holes (SPEC section 11), as the monitor's own parameters give them:
uint32 no_fly_entries            # poses inside a no-fly hole (the plan keeps setpoints area.hole_margin away)
float64 min_no_fly_distance      # smallest distance of any pose to a no-fly hole [m]; +inf without no-fly holes
