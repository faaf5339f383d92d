# A command to one pan-tilt-zoom head, spoken alike by the simulator and by every driver.
#
# Units follow REP 103: angles in radians, rates in rad/s, pan positive counter-clockwise seen
# from above, tilt positive up, both relative to the head's mount (pan 0 = mount heading,
# tilt 0 = horizontal). Zoom is the optical magnification factor (1 = widest, up to ~30).
# Every receiver clamps targets and rates to its configured mechanical limits and rejects
# non-finite numbers with an error; nothing drives a head past its limits.
#
# Deadman: a MODE_VELOCITY move lasts at most 0.5 s after the newest command, whatever its
# `duration`: a receiver stops it when no command at all arrived for its command_timeout (0.5 s
# by default, the drivers and the real-time simulator alike). A commander that wants a longer
# move re-sends it with the remaining duration, faster than that: every 0.1-0.2 s (5-10 Hz;
# lea_node every 0.15 s, its keepalive_period). Each command restarts `duration`. A commander
# that dies therefore leaves the head stopped within about 0.5 s of its last command (0.5 s and
# one check of the receiver's tick; measured 0.16-0.26 s after a SIGKILL on the emulated
# Pelco-D and ONVIF heads); an ONVIF camera also stops by itself after the ContinuousMove
# Timeout its driver sends (device_timeout, 1 s) if the driver dies too.

uint8 MODE_VELOCITY = 0      # move at pan_rate/tilt_rate/zoom_rate for `duration` s, then stop
uint8 MODE_ABSOLUTE = 1      # go to (pan, tilt, zoom); rates cap the slew (0 = head maximum)
uint8 MODE_RELATIVE = 2      # move by (pan, tilt) rad and by `zoom` magnification (0 = unchanged)
uint8 MODE_STOP = 3          # stop all axes now
uint8 MODE_PRESET_GOTO = 4   # recall preset `preset`
uint8 MODE_PRESET_SET = 5    # store the current position as preset `preset`
uint8 MODE_PRESET_CLEAR = 6  # forget preset `preset`

std_msgs/Header header       # stamp: when the command was issued; frame_id unused
uint8 mode

float64 pan                  # rad: absolute target, or delta in MODE_RELATIVE
float64 tilt                 # rad: absolute target, or delta in MODE_RELATIVE
float64 zoom                 # magnification: absolute target (0 = keep current), or delta

float64 pan_rate             # rad/s, signed in MODE_VELOCITY; speed cap otherwise (0 = max)
float64 tilt_rate            # rad/s, signed in MODE_VELOCITY; speed cap otherwise (0 = max)
float64 zoom_rate            # fraction of the head's zoom speed, -1 (wide) .. +1 (tele)

float64 duration             # s, MODE_VELOCITY only: > 0; the head stops when it elapses (deadman)
uint16 preset                # preset number for the MODE_PRESET_* modes (1..255 on Pelco-D)
