# The unimaged parts of the surveillance polygon (SPEC section 9), from coverage_monitor on
# coverage/gaps: each gap's outer ring in map [m] (z = 0), largest first. The same polygons
# end up in the gaps file (mission-plan --refly GAPS.json, mission/plan_refly).
std_msgs/Header header
geometry_msgs/Polygon[] polygons
float64[] areas                  # [m^2], one per polygon
float64 total_area               # area of all gaps, slivers below monitor.min_gap_area included [m^2]
