# A target fused from the detections of all cameras.
int32 id
string class_name
geometry_msgs/Point position         # m, world frame (ground plane)
geometry_msgs/Vector3 velocity       # m/s, world frame
float32[] feature                    # fused appearance feature
string[] observing_cameras           # cameras that see it now
float32 initial_confidence           # best confidence when first seen
float32 best_confidence              # best confidence reached so far
bool enhanced                        # best_confidence >= 0.9
builtin_interfaces/Time last_seen
