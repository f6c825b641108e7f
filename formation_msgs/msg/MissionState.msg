# State of the mission, owned and published by mode_supervisor on mission/state (reliable,
# transient local, republished at supervisor.rate and on every change). Together with
# mission/leader_trajectory it describes the formation completely: any node computes every
# agent's reference at any time t from the last message (mission clock, join, layout
# transition), so a restarted node loses nothing and consumers extrapolate between messages.
# Agents are ids 1..N; per-agent arrays have N entries, index i - 1 for agent i.

# Execution phase (SPEC section 8).
uint8 PHASE_IDLE=0        # no plan received
uint8 PHASE_READY=1       # plan received, not started: the formation holds still
uint8 PHASE_EXECUTING=2   # the mission clock runs (or the formation joins its start slots)
uint8 PHASE_PAUSING=3     # the mission clock decelerates to a stop (pause or abort)
uint8 PHASE_PAUSED=4      # stopped; mission/resume continues
uint8 PHASE_COMPLETE=5    # the end of the plan was reached; the formation holds
uint8 PHASE_ABORTED=6     # stopped for good; a new ExecuteMission goal may start again
uint8 PHASE_RETURNING=7   # flying home and landing (SPEC section 12): the end of a sortie, of the mission, an abort
uint8 PHASE_LANDED=8      # on the ground between sorties; mission/resume (or mission.auto_swap) takes off

# Formation mode (SPEC section 5).
uint8 MODE_IDLE=0          # no plan
uint8 MODE_SURVEILLANCE=1  # all UAVs unassigned, uniform line formation
uint8 MODE_INSPECTION=2    # some UAVs assigned to the active inspection area
uint8 MODE_COMPLETE=3      # the leader reached the end of its trajectory; setpoints hold

# stamp = time t_s of this state (node clock); frame_id = map
std_msgs/Header header
uint8 phase
uint8 mode
string reason            # why the phase is what it is (who paused, which fault, what was restored)
string plan_id           # the plan being executed (PolynomialTrajectory.plan_id); empty in IDLE
uint32 revision          # increments whenever the description below changes (a command, a phase, the line);
                         # health alone changes no setpoint and is published without a new revision

float64 mission_time     # mission time tau at the header stamp [s], in [0, duration]
float64 time_rate        # r = d tau / dt at the header stamp, in [0, 1]
float64 duration         # T, the duration of the leader trajectory [s]
float64 progress         # tau / T
uint32 lane              # index (0-based) of the lane the leader is on or heading to

# The mission clock as a function of the node clock t (exact extrapolation, also during a
# ramp): with s = t - clock_start, D = clock_ramp_duration, r0 = clock_rate_from,
# r1 = clock_rate_to, the rate ramps linearly from r0 to r1 over [0, D] and stays r1 after:
#   tau(t) = clock_mission_time + r0 s + (r1 - r0) s^2 / (2 D)            for 0 <= s <= D
#   tau(t) = clock_mission_time + D (r0 + r1) / 2 + r1 (s - D)              for s > D
# clamped to [0, duration]. While `joining`, the same clock drives the join time instead.
builtin_interfaces/Time clock_start
float64 clock_mission_time
float64 clock_rate_from
float64 clock_rate_to
float64 clock_ramp_duration

# Hold: where the formation holds when it is not at its slots of the plan (READY with a new
# plan, after COMPLETE or ABORTED): the camera centres, map frame [m]. Empty: at the slots.
geometry_msgs/Point[] hold_positions

# Join: before the mission clock starts, every agent flies from join_from[i] to its slot
# join_to[i] on its own altitude layer join_altitudes[i]: climb or descend to the layer, fly
# level to above the slot, climb or descend to it, each leg a rest-to-rest move of
# the durations join_durations (shared by all agents). The level flight passes the K corners
# join_via round the no-fly holes (SPEC section 11; z unused): K + 1 level sub-legs, so
# join_durations has K + 3 entries (climb, K + 1 level, descend) and join_via K * N points,
# corner-major (corner k of agent i at k * N + i - 1). The clock above drives the join time in
# [0, sum of join_durations]; the mission then starts at join_mission_time. join_ramps (empty:
# every leg minimum-jerk; else one entry per leg) is, for a long level leg, the share rho of its
# time each speed ramp takes: the leg ramps up to its peak speed along the minimum-jerk curve
# over the first rho of its time, holds it and ramps down over the last rho (0 for a
# minimum-jerk leg; mission_manager.core.trajectory.profile.cruise_shape).
bool joining
geometry_msgs/Point[] join_from
geometry_msgs/Point[] join_to
float64[] join_altitudes
float64[] join_durations
geometry_msgs/Point[] join_via
float64[] join_ramps
float64 join_mission_time

# Layout transition in mission time (SPEC section 8 "Physical envelope"): every agent's
# coverage length is l_i = (1 - lambda) layout_from[i] + lambda layout_to[i], lambda(tau) moving
# from transition_lambda (rate transition_rate, d lambda / d tau) at tau = transition_start to
# transition_target on a trapezoidal profile: |d lambda/d tau| <= transition_max_rate,
# |d2 lambda/d tau2| <= transition_max_accel. So the footprints tile at every instant.
uint8 TRANSITION_SMOOTH=0   # the product's transitions (formation.transition: smooth)
uint8 TRANSITION_PAPER=1    # the paper's first-order dynamics towards target_coverage_lengths
uint8 transition_mode
float64[] layout_from
float64[] layout_to
bool[] transition_assigned       # the agents of layout_to that inspect while lambda > 0
float64 transition_start
float64 transition_lambda
float64 transition_rate
float64 transition_target
float64 transition_max_rate
float64 transition_max_accel

# What the formation converges to: target coverage length l_i^d per agent [m], which agents are
# assigned, and the side eta the line's far edge is anchored to (+1: its left end stays at
# -L/2, -1: its right end at +L/2, 0: centred). Surveillance: all L / N, none assigned.
float64[] target_coverage_lengths
bool[] target_assigned
int8 formation_side

# Active inspection (valid when mode == MODE_INSPECTION; zero / empty otherwise).
uint32 inspection_id             # increments with every accepted request, 0 = none yet
geometry_msgs/Point inspection_center   # map frame [m], z = 0
float64 inspection_length        # side of the square inspection area, across track [m]
uint32[] assigned_ids            # 1-based ids of the assigned UAVs
int8 inspection_side             # eta: +1 right of the direction of travel, -1 left, 0 none
float64 inspection_near_time     # mission time the leader reaches the area's near edge [s]
float64 inspection_far_time      # ... and passes its far edge (the formation returns) [s]

# Why the last inspection request was rejected (empty if the last one was accepted), and its
# code (RequestInspection.Response.CODE_*).
string last_rejection
uint8 last_rejection_code
# Fleet health (SPEC section 9), from uav_<i>/pose: one entry per agent.
uint8 HEALTH_OK=0        # fresh poses, on track
uint8 HEALTH_LAGGING=1   # above fleet.max_tracking_error (not yet for fleet.error_timeout), or poses ageing
uint8 HEALTH_LOST=2      # no pose for fleet.pose_timeout, or off track for fleet.error_timeout
bool closed_loop         # false: no pose received yet, the mission runs open loop (health all OK)
uint8[] health
string[] health_reasons  # why, per agent ("" when OK)
# Agents sharing the swath: an inactive agent (lost, or recovered and not re-admitted yet) holds
# at lost_positions[i] and the active ones cover L between them.
bool[] active
geometry_msgs/Point[] lost_positions
# Sorties (SPEC section 12; all 0 / empty when the battery is unlimited, energy.battery_wh 0).
uint32 sortie               # the sortie flying, returning or just landed (1-based; 0 before the first take-off)
uint32 sortie_count         # sorties in all as it now stands (one more for every early return)
uint8 landing_phase         # what RETURNING ends in: PHASE_LANDED, PHASE_COMPLETE or PHASE_ABORTED
bool leaving                # PAUSING: the line stops to return home (a seam, a low battery, an abort)
float64[] energy_used       # [J] per agent, by the energy model over its setpoints since its last take-off
float64[] energy_remaining  # [J] per agent left in its battery (the reserve included)
bool[] energy_measured      # per agent: energy_remaining from uav_<i>/battery (false: the model's prediction)

# Photo mode (SPEC section 13): the mission clock's slow-downs for inspections' frames, one entry
# per accepted inspection of this plan, in order. From slowdown_from the clock ramps to r =
# slowdown_rate and runs at it over [slowdown_start, slowdown_end], then back to 1. Over it every
# UAV's frames from its first planned one at or after slowdown_start to its last at or before
# slowdown_end (X apart in mission time) are laid anew at n = floor(X / (r trigger_interval))
# equal steps (core.execution.slowdown): the lower UAVs' shorter frames keep the front overlap,
# and no two frames come closer than trigger_interval. Empty in video mode.
float64[] slowdown_rate
float64[] slowdown_from
float64[] slowdown_start
float64[] slowdown_end
