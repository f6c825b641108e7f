# Formation reference from distance_computer (SPEC section 4), one message per tick.
# Formation frame F: +y along the lane axis (direction of travel of the current lane),
# +x across it to the right of +y, +z up. R(formation_yaw) rotates F into map:
# a vector (dx, dy, dz) in F is (dx sin(yaw) + dy cos(yaw), -dx cos(yaw) + dy sin(yaw), dz) in map.
# Agents are ids 1..N; every array below has N entries, index i - 1 for agent i.

uint8 MODE_IDLE=0
uint8 MODE_SURVEILLANCE=1
uint8 MODE_INSPECTION=2
uint8 MODE_COMPLETE=3

# stamp = time of the leader reference these offsets belong to (node clock); frame_id = map
std_msgs/Header header
uint8 mode                   # same values as MissionState.mode
uint8 phase                  # MissionState.PHASE_* this tick was computed for
string plan_id               # the plan these offsets belong to
float64 mission_time         # tau these offsets were computed at [s]
float64 time_rate            # r = d tau / dt [1]
uint32 state_revision        # MissionState.revision these offsets were computed from

# Map-frame angle of F's +y axis [rad]; also the yaw of every agent's setpoint.
float64 formation_yaw

# Formation state s = [p_0, l_alpha, l_beta].
geometry_msgs/Point leader_position    # p_0, map frame [m] (shifted by p_shift in inspection)
geometry_msgs/Vector3 leader_velocity  # d sigma/dt of the reference as flown (r d sigma/d tau), map frame [m/s]
float64 length_unassigned    # l_alpha: line covered by the unassigned UAVs, the sum of their shares (1 - s) l_i [m]
float64 length_assigned      # l_beta: line covered by the assigned UAVs, the sum of their shares [m]
float64 length_surveillance  # l_alpha^s: surveillance swath L [m]

# delta_{i-1,i} in F, i = 1..N (the leader->1 offset first) [m]:
# p_i = p_{i-1} + R(formation_yaw) delta_{i-1,i}.
geometry_msgs/Vector3[] chain_offsets

float64[] coverage_lengths   # l_i, footprint side across track [m] (neighbours overlap by MissionGeometry.side_overlap)
float64[] footprint_widths   # w_i, footprint side along track [m]
float64[] altitudes          # h_i above ground [m]
float64[] gsd                # ground sample distance l_i / image width [m/px]
bool[] assigned              # lambda_i: true if agent i inspects
geometry_msgs/Point[] positions   # absolute camera centre setpoints p_i, map frame [m]
bool[] active                     # agents sharing the swath; an inactive agent holds its last setpoint (MissionState.lost_positions)
