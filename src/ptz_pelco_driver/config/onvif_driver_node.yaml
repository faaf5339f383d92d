# onvif_driver_node: one ONVIF PTZ camera (onvif-zeep), speaking ptz/cmd -> ptz/state like the
# simulator and pelco_driver_node. Units REP 103: rad, rad/s, pan + counter-clockwise seen from
# above, tilt + up, zoom = optical magnification. Run it in the camera's namespace:
#   PTZ_ONVIF_CREDENTIALS=admin:secret install/ptz_pelco_driver/lib/ptz_pelco_driver/onvif_driver_node \
#     --ros-args -r __ns:=/cam0 -p host:=192.0.2.10 \
#     --params-file install/ptz_pelco_driver/share/ptz_pelco_driver/config/onvif_driver_node.yaml
# Values below are the defaults: the paper's camera as ptz_common/defaults.py writes it once (the
# node's defaults are read from there; a test keeps this file equal to them).
/**:
  ros__parameters:
    # ---- connection -----------------------------------------------------------------------
    host: 127.0.0.1           # camera address
    port: 80                  # HTTP port of the ONVIF device service (/onvif/device_service)
    credentials_file: ''      # file with "username:password" (or "username:" / "password:" lines); chmod 600
    credentials_env: PTZ_ONVIF_CREDENTIALS   # env variable with "username:password", used when no file is given
    password_digest: true     # WS-Security PasswordDigest; false = PasswordText (only for cameras that need it)
    wsdl_dir: ''              # onvif-zeep WSDL directory; '' = site-packages/wsdl installed with onvif-zeep
    profile_token: ''         # media profile to drive; '' = the first profile with a PTZ configuration
    request_timeout: 2.0      # s, HTTP timeout of every SOAP call
    reconnect_min: 0.5        # s, first reconnect delay when the camera is unreachable
    reconnect_max: 10.0       # s, cap of the exponential reconnect backoff
    # ---- rates ----------------------------------------------------------------------------
    poll_rate: 5.0            # Hz: GetStatus polling and ptz/state publication
    tick_rate: 20.0           # Hz: deadman, limit guard, ContinuousMove refresh
    diagnostics_rate: 1.0     # Hz: /diagnostics (0 = off)
    stop_and_exit: false      # true: connect, send one Stop, exit (0 sent, 1 not); launch_lcu.sh runs this after the driver died, for cameras that ignore the ContinuousMove Timeout
    # ---- the head -------------------------------------------------------------------------
    camera_id: ''             # PtzState.camera_id; '' = the namespace name (cam0 for /cam0)
    frame_id: ''              # PtzState header frame; '' = <camera_id>_base
    command_timeout: 0.5      # s: a velocity move stops when NO command arrived for this long (deadman)
    stale_timeout: 1.5        # s without a GetStatus reading -> STATUS_STALE; velocity moves then stop
    limit_lookahead: 0.25     # s of predicted travel kept clear of the limits while moving
    device_timeout: 1.0       # s, cap of the ContinuousMove Timeout: the camera stops by itself if we die
    resend_interval: 0.4      # s: ContinuousMove refresh period while moving (must be < device_timeout)
    # ---- calibration: generic spaces (x, y in [-1, 1], zoom in [0, 1]) to REP 103 -------------
    pan_at_x_minus1: 3.141592653589793    # rad, REP 103 pan at x = -1 (swap the ends to invert)
    pan_at_x_plus1: -3.141592653589793    # rad, at x = +1 (default: x grows clockwise, to the right)
    tilt_at_y_minus1: -1.5707963267948966 # rad, REP 103 tilt at y = -1
    tilt_at_y_plus1: 1.5707963267948966   # rad, at y = +1
    pan_speed_at_1: 0.17453292519943295   # rad/s at generic pan velocity 1 (10 deg/s)
    tilt_speed_at_1: 0.17453292519943295  # rad/s at generic tilt velocity 1
    zoom_norm_points: [0.0, 1.0]          # generic zoom positions ...
    zoom_factor_points: [1.0, 30.0]       # ... and their magnification
    zoom_traverse_s: 3.5      # s from wide to tele at zoom velocity 1 (predicts zoom travel)
    # ---- configured limits --------------------------------------------------------------------
    pan_min: -3.0543261909900767    # rad (-175 deg)
    pan_max: 3.0543261909900767     # rad (+175 deg)
    tilt_min: -0.6108652381980153   # rad (-35 deg)
    tilt_max: 0.6108652381980153    # rad (+35 deg)
    zoom_min: 1.0             # magnification
    zoom_max: 30.0            # magnification
    max_pan_rate: 0.17453292519943295    # rad/s; also capped by pan_speed_at_1
    max_tilt_rate: 0.17453292519943295   # rad/s
    # ---- optics (ptz_common.optics: ln tan(hfov/2) linear in ln zoom) and mount -----------------
    fov_zoom_points: [1.0, 30.0]       # zoom factors of the FOV table
    hfov_points: [1.0471975511965976, 0.03848526714759594]   # rad (60 deg; 2.205 deg, the ideal lens: tan(hfov/2) ~ 1/zoom)
    aspect_ratio: 1.7777777777777777   # sensor width / height (1920 x 1080): gives the vertical FOV
    mount_x: 0.0              # m
    mount_y: 0.0              # m
    mount_z: 6.0              # m
    mount_yaw: 0.0            # rad, world yaw of pan = 0, counter-clockwise from +x
