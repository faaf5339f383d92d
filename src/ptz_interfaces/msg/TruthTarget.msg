# Simulator ground truth for one target.
int32 id
string class_name                    # "person" or "vehicle"
geometry_msgs/Point position         # m, world frame, centre of the footprint on the ground
float64 heading                      # rad, world yaw of the direction of travel
float64 speed                        # m/s
float64 length                       # m, footprint along heading
float64 width                        # m
float64 height                       # m
float64 difficulty                   # 0 (easy) .. 1 (hard): per-target detector difficulty
string[] visible_in                  # cameras whose view contains it, unoccluded enough to detect
float32[] confidence                 # expected detector confidence per camera, order of SimTruth.camera_ids
float32 best_confidence              # highest confidence any camera reached in this episode
bool enhanced                        # the success rule held: observed confidence >= 0.9 on
                                     # confirm_frames consecutive frames of one camera
bool enhanced_noise_free             # the same rule on the noise-free expected confidence
