# pelco_driver_node: Pelco-D heads on one RS-485 bus, speaking ptz/cmd -> ptz/state like the
# simulator. Units REP 103: rad, rad/s, pan + counter-clockwise seen from above, tilt + up,
# zoom = optical magnification. Run it in the camera's namespace:
#   install/ptz_pelco_driver/lib/ptz_pelco_driver/pelco_driver_node --ros-args -r __ns:=/cam0 \
#     --params-file install/ptz_pelco_driver/share/ptz_pelco_driver/config/pelco_driver_node.yaml
# Values below are the defaults: the paper's camera (tables 6-7: +-175 deg pan, +-35 deg tilt,
# 10 deg/s, 1-30x, 60 deg wide, 1920x1080, 3.5 s zoom traverse, 6 m pole) as ptz_common/defaults.py
# writes it once; the node's defaults are read from there and a test keeps this file equal to them.
/**:
  ros__parameters:
    # ---- the bus ------------------------------------------------------------------------
    port: /dev/ttyUSB0        # serial device or pyserial URL (loop://, /dev/pts/N, /dev/serial/by-id/...)
    baudrate: 2400            # Pelco-D default; 4800 and 9600 are common (must match the head)
    rs485: auto               # kernel RS-485 mode (TIOCSRS485): auto = use it if the port has it, on, off
    reply_timeout: 0.15       # s to wait for a position reply before giving up on that query
    general_replies: true     # decode the 4-byte general response (FF addr alarm sum) some heads send
    reconnect_min: 0.2        # s, first reopen delay after the port went away (unplugged adapter)
    reconnect_max: 5.0        # s, cap of the exponential reopen backoff
    # ---- rates ----------------------------------------------------------------------------
    poll_rate: 4.0            # Hz: position queries (pan, tilt, zoom per head) and ptz/state; at
                              # 2400 baud each poll of one head takes ~6 frame times (0.18 s of wire)
    tick_rate: 50.0           # Hz: deadman and limit-guard checks
    diagnostics_rate: 1.0     # Hz: /diagnostics (0 = off)
    stop_and_exit: false      # true: open the port, send every head a Stop, exit (0 sent, 1 not); launch_lcu.sh runs this after the driver died (a Pelco-D head keeps its last move)
    # ---- several heads on this bus (leave out for one head in the node's namespace) ---------
    # heads: [cam0, cam1]     # camera ids; topics <id>/ptz/cmd, <id>/ptz/state, <id>/joint_states;
    # cam1.address: 2         # any per-head parameter below can be given per head as <id>.<name>
    # ---- the head -------------------------------------------------------------------------
    address: 1                # Pelco-D address, 1..255 (set by the head's DIP switches or OSD menu)
    camera_id: ''             # PtzState.camera_id; '' = the namespace name (cam0 for /cam0)
    frame_id: ''              # PtzState header frame; '' = <camera_id>_base
    command_timeout: 0.5      # s: a velocity move stops when NO command arrived for this long, even
                              # inside its duration (deadman); commanders re-send faster than this
    stale_timeout: 1.0        # s without a position reply -> STATUS_STALE; velocity moves then stop
    limit_lookahead: 0.15     # s of predicted travel kept clear of the limits while jogging
    limit_approach_time: 0.5  # s: near a limit pan/tilt slow (rate <= room / this), so a guard tick
                              # late by less than this cannot let a jog through (0 = full speed)
    resend_interval: 1.0      # s: an unchanged motion frame is repeated this often (noisy lines)
    zoom_speed_control: true  # send Pelco "set zoom speed" (0..3) from |zoom_rate|
    # ---- calibration (see ptz_pelco_driver/pelco_calibration.py) ----------------------------
    pan_offset: 0.0           # rad: REP 103 pan when the head reports pan 0
    tilt_offset: 0.0          # rad: REP 103 tilt when the head reports tilt 0
    pan_inverted: true        # the head's pan grows clockwise from above (right), as upright heads do
    tilt_inverted: false      # false: tilt grows upwards, below the horizon sent as 36000 - x
    speed_index_points: [1.0, 63.0]                        # speed bytes (1..63) of the speed tables
    pan_speed_points: [0.0017453292519943296, 0.17453292519943295]   # rad/s at those bytes (0.1, 10 deg/s)
    tilt_speed_points: [0.0017453292519943296, 0.17453292519943295]  # rad/s, tilt
    turbo_pan_speed: 0.0      # rad/s of pan turbo (data1 = 0xFF); 0 = never use turbo
    zoom_raw_points: [0.0, 65535.0]       # raw lens positions (0x4F / 0x5D) ...
    zoom_factor_points: [1.0, 30.0]       # ... and their magnification
    zoom_traverse_s: 3.5      # s from wide to tele at zoom speed 3 (predicts zoom travel at the limits)
    # ---- configured limits (inside the head's own hard stops) -------------------------------
    pan_min: -3.0543261909900767    # rad (-175 deg)
    pan_max: 3.0543261909900767     # rad (+175 deg)
    tilt_min: -0.6108652381980153   # rad (-35 deg)
    tilt_max: 0.6108652381980153    # rad (+35 deg)
    zoom_min: 1.0             # magnification
    zoom_max: 30.0            # magnification
    max_pan_rate: 0.17453292519943295    # rad/s (10 deg/s); also capped by the speed table
    max_tilt_rate: 0.17453292519943295   # rad/s
    # ---- optics: horizontal FOV per zoom (ptz_common.optics: ln tan(hfov/2) linear in ln zoom) --
    fov_zoom_points: [1.0, 30.0]       # zoom factors of the FOV table
    hfov_points: [1.0471975511965976, 0.03848526714759594]   # rad (60 deg; 2.205 deg, the ideal lens: tan(hfov/2) ~ 1/zoom)
    aspect_ratio: 1.7777777777777777   # 1920 x 1080 sensor; gives the vertical FOV
    # ---- mount pose in the world frame ----------------------------------------------------
    mount_x: 0.0              # m
    mount_y: 0.0              # m
    mount_z: 6.0              # m, pole height
    mount_yaw: 0.0            # rad, world yaw of pan = 0, counter-clockwise from +x
