# The Global Planner's task for one camera.

int32 NO_TARGET = -1

string camera_id
int32 global_target_id       # NO_TARGET: stay idle
string class_name            # class of the target ("person", "vehicle", ...); '' when unknown or idle
float32[] feature            # appearance feature of the target, for the LEA's comparator; empty if unknown
bool has_bearing             # bearing and elevation are valid (else both are 0 and meaningless)
float64 bearing              # rad, world yaw from this camera's mount to the target
float64 elevation            # rad, from this camera's mount to the target
bool position_known          # world_position and distance are valid (else all 0 and meaningless)
geometry_msgs/Point world_position   # m, fused target position in the world frame
float64 distance             # m, ground distance from this camera's mount to world_position
geometry_msgs/Vector3 world_velocity   # m/s, the fused track's ground velocity (z 0) at header.stamp, for the LEA to
                             # predict where the target has gone; valid with position_known, zero when unknown
float32[] probabilities      # this camera's row of the probability matrix, columns = AssignmentArray.target_ids
bool locked                  # the LEA is still on an earlier task; this assignment repeats it
