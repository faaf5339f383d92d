# Live evaluation metrics of the simulator (paper section 4.3), since the last reset.
std_msgs/Header header
uint64 step
uint32 num_targets
uint32 num_covered                   # targets in some camera's view now
uint32 num_enhanced                  # targets the success rule confirmed: observed confidence >= 0.9
                                     # on confirm_frames consecutive frames of one camera
float64 coverage                     # num_covered / num_targets, this step
float64 acr                          # mean coverage over the steps so far (eq. 15, one episode)
float64 vera                         # num_enhanced / num_targets (eq. 16, the one success rule)
float64 mean_confidence              # mean best confidence of the covered targets, this step
uint32 num_enhanced_noise_free       # the same rule on the noise-free expected confidence
float64 vera_noise_free              # num_enhanced_noise_free / num_targets (reported beside vera)
