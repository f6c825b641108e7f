# State of the mission, published by mode_supervisor (transient local: late joiners get it).

uint8 MODE_IDLE=0          # no leader trajectory received yet
uint8 MODE_SURVEILLANCE=1  # all UAVs unassigned, uniform line formation
uint8 MODE_INSPECTION=2    # some UAVs assigned to the active inspection area
uint8 MODE_COMPLETE=3      # the leader reached the end of its trajectory; setpoints hold

# stamp = time of this state (node clock); frame_id = map
std_msgs/Header header
uint8 mode

# Mission clock: mission_start is the leader trajectory's start stamp (its time 0).
builtin_interfaces/Time mission_start
float64 elapsed          # time since mission_start [s] (0 before the start)
float64 duration         # total duration of the leader trajectory [s]
float64 progress         # elapsed / duration, clamped to [0, 1]
uint32 lane              # index (0-based) of the lane the leader is on or heading to

# Active inspection (valid when mode == MODE_INSPECTION; zero / empty otherwise).
uint32 inspection_id             # increments with every accepted request, 0 = none yet
geometry_msgs/Point inspection_center   # map frame [m], z = 0
float64 inspection_length        # side of the square inspection area, across track [m]
uint32[] assigned_ids            # 1-based ids of the assigned UAVs
int8 inspection_side             # eta: +1 right of the direction of travel, -1 left, 0 none

# What the formation should converge to (the distance computer integrates towards it):
# target coverage length l_i^d per agent [m] (index i - 1), which agents are assigned, and the
# side eta the line's far edge is anchored to (+1: its left end stays at -L/2, -1: its right
# end at +L/2, 0: centred). Surveillance: all L / N, none assigned.
float64[] target_coverage_lengths
bool[] target_assigned
int8 formation_side

# Why the last inspection request was rejected (empty if the last one was accepted).
string last_rejection
