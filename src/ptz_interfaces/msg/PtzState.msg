# The measured state of one pan-tilt-zoom head, published by the simulator or by a driver.
# Units as in PtzCommand (REP 103: rad, rad/s, pan + counter-clockwise, tilt + up; zoom factor).

uint8 STATUS_OK = 0          # head answers and state is fresh
uint8 STATUS_STALE = 1       # no fresh position reading within the driver's timeout
uint8 STATUS_FAULT = 2       # link down or device fault; see status_message

std_msgs/Header header       # stamp: time of the reading; frame_id: camN_base
string camera_id             # e.g. "cam0" (namespace name without the slash)

float64 pan                  # rad, relative to mount heading
float64 tilt                 # rad, relative to horizontal
float64 zoom                 # optical magnification factor
float64 pan_rate             # rad/s, current (signed)
float64 tilt_rate            # rad/s, current (signed)
float64 zoom_rate            # fraction of full zoom speed, current (signed, + = tele)
float64 hfov                 # rad, horizontal field of view at this zoom
float64 vfov                 # rad, vertical field of view at this zoom
bool moving                  # any axis in motion

float64 pan_min              # rad, mechanical/configured limits
float64 pan_max
float64 tilt_min
float64 tilt_max
float64 zoom_min
float64 zoom_max
float64 max_pan_rate         # rad/s
float64 max_tilt_rate        # rad/s

geometry_msgs/Point mount_position   # m, the head's optical centre in the world frame
float64 mount_yaw                    # rad, world yaw of pan = 0 (counter-clockwise from +x)

uint8 status
string status_message
