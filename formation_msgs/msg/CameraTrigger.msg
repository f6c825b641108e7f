# A frame is due (SPEC section 13, camera.mode photo): on uav_<i>/camera_trigger, published by
# distance_computer (the node that owns the setpoints) in the tick in which the mission clock
# passes the frame's planned time. A camera driver or the MAVLink bridge takes the frame; a
# consumer that counts `sequence` sees a dropped trigger as a gap in it.
std_msgs/Header header          # stamp: when it fell due (the node time the mission clock reached the frame's), frame_id map
string plan_id                  # the plan the frame schedule is of
uint32 sequence                 # the frame's index in this UAV's schedule of the plan (0-based)
float64 mission_time            # tau of the frame in the plan [s]
geometry_msgs/Point position    # the frame's planned camera centre, map [m]
