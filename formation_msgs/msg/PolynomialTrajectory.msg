# Time-parametrised reference of the virtual leader (SPEC section 3): a piecewise polynomial
# sigma(t) = [x, y, z, yaw](t) over m segments. Any consumer can evaluate it exactly:
#   find segment j with start_j <= t - t0 < start_j + durations[j] (start_j = sum of earlier
#   durations), tau = t - t0 - start_j, then  x(t) = sum_k coefficients_x[j*(degree+1)+k] * tau^k
#   (ascending powers of the segment-local time tau in seconds); likewise y, z, yaw.
# The time variable is the mission time tau (0 at the plan's start), owned by mode_supervisor
# (MissionState). Before tau = 0 the leader is at rest at the first waypoint; after the last
# segment at rest at the last waypoint. The plan is timeless: the same waypoints and settings
# give a byte-identical message (stamp 0) and the same plan_id.

# stamp = 0 (plans carry no time; see MissionState for the mission clock); frame_id = map
std_msgs/Header header

# Content hash (sha256, hex) of this plan: the polynomial, its lanes and limits, the formation
# frame and the geometry. Commands name plans by it (ExecuteMission.plan_id).
string plan_id

# The mission geometry the waypoints were planned for (coverage_planner's mission/geometry).
MissionGeometry geometry

# Frame the formation offsets rotate with: "lane_axis" (fixed across lane changes) or
# "heading" (the paper: the leader heading psi).
string formation_frame

# Polynomial degree k_n; each segment has degree + 1 coefficients per axis.
uint32 degree

# Segment durations T_1..T_m [s], all > 0.
float64[] durations

# Coefficients, segment-major, ascending powers of tau [m / s^k]; length m * (degree + 1).
float64[] coefficients_x
float64[] coefficients_y
float64[] coefficients_z
# Heading psi [rad, map frame, ENU: 0 = +x east, counter-clockwise], unwrapped (continuous).
float64[] coefficients_yaw

# Index (0-based) of the coverage lane each segment belongs to; transit segments between
# lanes carry the index of the lane they lead to. Length m.
uint32[] segment_lanes

# The formation's coverage length L at the end of each segment [m] (SPEC section 11, a swath
# fitted to each cell); empty = geometry.coverage_length throughout. On a segment whose value
# differs from the one before it (a hold: the leader at rest) L goes from the one to the other
# as L_a + (L_b - L_a) s(u), s(u) = 10u^3 - 15u^4 + 6u^5, u = tau / T_j; elsewhere it is constant.
# Length m.
float64[] segment_coverage_lengths

# The line's axis at the end of each segment [rad, map frame, unwrapped] when cells are swept in
# their own directions (SPEC section 11); empty = lane_axis_yaw throughout. On a segment whose
# value differs from the one before it (a hold: the leader at rest, the same segment as the
# re-spacing's) the axis turns from the one to the other as psi_a + (psi_b - psi_a) s(u), the
# same s(u) as segment_coverage_lengths; elsewhere it is constant. It is +y of the formation
# frame in formation.frame = lane_axis, and lane k is swept along the axis of its last segment.
# Length m.
float64[] segment_axis_yaws

# Map-frame angle of the lane axis: the direction lane 0 is flown in (the sweep direction).
# Lanes alternate: even lanes are flown along it, odd lanes against it (along their own axis,
# segment_axis_yaws, when cells turn the line). +y of the formation frame in the default
# formation.frame = lane_axis.
float64 lane_axis_yaw
# Spacing of the lane centre lines, i.e. the formation coverage length L the waypoints were
# planned for [m] (0 for a single lane).
float64 lane_spacing

# Dense post-check of the solved trajectory (>= 50 samples per segment) [m/s], [m/s^2].
float64 max_speed
float64 max_acceleration
# The limits the trajectory was solved for [m/s], [m/s^2].
float64 speed_limit
float64 acceleration_limit
# Rounds of time stretching the optimiser needed to satisfy the limits (0 = first solve).
uint32 stretch_rounds
# Cruise speed the lanes are flown at [m/s].
float64 cruise_speed
# Length of the path the leader reference actually flies (dense) [m].
float64 trajectory_length
# Largest speed every agent's surveillance reference reaches over the plan (dense) [m/s], the
# v_i of the setpoint continuity bound (SPEC section 8); index i - 1 for agent i.
float64[] agent_max_speeds
