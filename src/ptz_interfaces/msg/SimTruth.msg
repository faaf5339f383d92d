# Simulator ground truth, published every simulation step.
std_msgs/Header header               # frame_id: world
uint64 step
float64 sim_time                     # s since reset
string scenario
string[] camera_ids
TruthTarget[] targets
