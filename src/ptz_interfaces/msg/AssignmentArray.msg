# One decision of the Global Planner Agent: a task per camera.
std_msgs/Header header
uint32 decision_step         # increases by one per decision
int32[] target_ids           # column order of every Assignment.probabilities row
Assignment[] assignments
