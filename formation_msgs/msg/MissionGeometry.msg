# The mission geometry a plan was made for (SPEC sections 1, 4, 8), owned by coverage_planner.
# Published latched on mission/geometry beside mission/waypoints, and carried inside
# PolynomialTrajectory.geometry, so every downstream node takes L, N, the camera and the
# physical envelope from the plan itself, never from a parameter copy of its own.

# sha256 (hex) of the mission/waypoints content this geometry belongs to: positions and
# orientations of every pose as float64, in order (stamps and frame excluded).
string waypoints_digest

# Surveillance polygon, flat [x1, y1, x2, y2, ...], map frame [m].
float64[] polygon

# WGS84 origin of the map frame (east-north-up about it), when known (an area given as a
# GeoJSON/KML/.plan file, or area.origin): latitude, longitude [deg], altitude [m].
bool origin_set
float64 origin_latitude
float64 origin_longitude
float64 origin_altitude

uint32 fleet_size                 # N
float64 coverage_length           # formation coverage length L = the lane spacing = sum of the shares [m]
# Side overlap s (SPEC section 13): neighbouring footprints overlap by s of their length, so each
# UAV adds a share (1 - s) l_i of its footprint l_i to the line; 0 = edge to edge (the paper).
float64 side_overlap
# Camera mode (SPEC section 13): video, the paper's continuous imaging, or photo: discrete frames,
# the leader no faster than camera_speed_bound (the trigger interval and the motion blur allow).
uint8 CAMERA_VIDEO = 0
uint8 CAMERA_PHOTO = 1
uint8 camera_mode
float64 trigger_interval          # photo: shortest time between two frames [s]
float64 exposure_time             # photo [s]
float64 front_overlap             # photo: fraction of a frame the next one repeats along track
float64 max_blur_px               # photo: largest smear during an exposure [px]
float64 camera_speed_bound        # photo: the fastest ground speed every UAV's frames allow [m/s]; 0 in video
float64 surveillance_altitude     # every agent's altitude in surveillance, l_i / (2 tan(alpha/2)) [m]
float64 surveillance_gsd          # ground sample distance in surveillance, l_i / image_width_px, l_i = L / (N (1 - s)) [m/px]

# Camera (identical on every UAV): alpha across track (long image side), beta along track [rad].
float64 horizontal_fov
float64 vertical_fov
uint32 image_width_px
uint32 image_height_px

# Physical envelope of every agent (SPEC section 8). Altitude bounds 0 = no bound.
float64 min_altitude              # [m]
float64 max_altitude              # [m]
float64 max_climb_rate            # [m/s]
float64 max_descent_rate          # [m/s], positive
float64 max_agent_speed           # horizontal speed bound of every agent [m/s]
float64 max_agent_acceleration    # horizontal acceleration bound of every agent [m/s^2]
float64 max_gsd                   # coarsest GSD any layout may give [m/px]; 0 = no bound

# Holes in the area (SPEC section 11): their vertices flat [x1, y1, ...] one hole after another,
# the vertex count and kind of each; no camera centre within hole_margin of a no-fly hole.
uint8 HOLE_NO_FLY = 0
uint8 HOLE_NO_CARE = 1
float64[] holes
uint32[] hole_vertex_counts
uint8[] hole_kinds
float64 hole_margin               # [m]

# A swath fitted to each cell (SPEC section 11): the coverage length each lane is flown at [m]
# (lane k at index k; empty = every lane at coverage_length), and the waypoints (indices into
# mission/waypoints) at which the line re-spaces from the swath before to the next lane's: the
# leader holds there while the line narrows or widens (PolynomialTrajectory
# segment_coverage_lengths has the timing).
float64[] lane_coverage_lengths
uint32[] respace_waypoints

# Each cell swept in its own direction (SPEC section 11): the map-frame axis each lane is swept
# along [rad, ENU, unwrapped] (lane k at index k; even lanes are flown along it, odd lanes
# against it; empty = every lane along PolynomialTrajectory.lane_axis_yaw). Where two lanes'
# axes differ, a respace_waypoints entry on the transit between them is where the leader holds
# while the line turns about it (PolynomialTrajectory segment_axis_yaws has the timing).
float64[] lane_axis_yaws

# The ground (SPEC section 14): the DEM the plan was made over (area.terrain_file, an absolute
# path; empty = flat ground at z = 0) and the sha256 of its bytes. Every node that flies over it
# reads that file about the origin above and refuses one whose content has changed since.
string terrain_file
string terrain_digest
