# A target fused from the detections of all cameras.
int32 id
string class_name
bool position_known                  # position and velocity are valid (the target has a ground
                                     # foot point); else both are 0 and only bearings are known
geometry_msgs/Point position         # m, world frame (ground plane)
geometry_msgs/Vector3 velocity       # m/s, world frame
float32[] feature                    # fused appearance feature; empty if none was seen
string[] observing_cameras           # cameras that see it in this decision's frames
float32[] camera_confidences         # detector confidence of each observing camera, parallel
                                     # to observing_cameras (same length, same order)
string[] assigned_cameras            # cameras whose task in this decision is this target
                                     # (several when idle cameras double up; empty: none)
float32 initial_confidence           # best confidence when first seen
float32 best_confidence              # best confidence reached so far
bool enhanced                        # an LEA reported DONE on it (the success rule held)
builtin_interfaces/Time last_seen
