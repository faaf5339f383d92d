std_msgs/Header header               # frame_id: world
GlobalTarget[] targets
