# The Global Planner's task for one camera.

int32 NO_TARGET = -1

string camera_id
int32 global_target_id       # NO_TARGET: stay idle
float32[] feature            # appearance feature of the target, for the LEA's comparator
float64 bearing              # rad, world yaw from this camera's mount to the target
float64 elevation            # rad, from this camera's mount to the target
geometry_msgs/Point world_position   # m, fused target position in the world frame
float32[] probabilities      # this camera's row of the probability matrix, columns = AssignmentArray.target_ids
bool locked                  # the LEA is still on an earlier task; this assignment repeats it
