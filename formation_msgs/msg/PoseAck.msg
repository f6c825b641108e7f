# Lock-step simulation: a consumer of uav_<i>/pose (mode_supervisor, coverage_monitor with
# sim.ack true) says which poses it has processed, on sim/ack. fleet_simulator (sim.lockstep
# naming the consumers) does not advance simulated time until every one of them has processed
# every pose of the last step, so a stall of the machine slows the simulation instead of
# ageing poses or dropping them. Real vehicles and their bridges never see this topic.
std_msgs/Header header     # stamp: the consumer's clock when sent
string node                # the consumer's node name
float64[] pose_stamps      # index i-1: stamp [s] of the newest uav_<i>/pose processed (0: none yet)
