# Example: the ONVIF driver of one camera's LCU. Copy it, set `host` (and `port` if the camera's
# ONVIF service is not on 80), put the camera's "user:password" in a file only you can read,
# then start the LCU:
#
#   cp install/ptz_pelco_driver/share/ptz_pelco_driver/config/examples/lcu_onvif.yaml cam1_onvif.yaml
#   echo 'admin:secret' > /etc/ptz/cam1.cred && chmod 600 /etc/ptz/cam1.cred
#   scripts/launch_lcu.sh --driver onvif --camera cam1 --driver-params cam1_onvif.yaml \
#     --lea-params cam1_lea.yaml        # from ptz_lea_node's config/examples/lea_onnx.yaml
#
# A file needs only what differs from the defaults: every parameter left out keeps the value
# that config/onvif_driver_node.yaml documents. The calibration below is ONVIF's generic spaces
# as the emulated camera (onvif_emulator) uses them; check your camera's (src/ptz_pelco_driver/
# README.md, "ONVIF"). Units are REP 103: rad, rad/s, pan + counter-clockwise seen from above,
# tilt + up, zoom = optical magnification.
/**:
  ros__parameters:
    # ---- the camera: change these first ---------------------------------------------------
    host: 192.0.2.10          # the camera's address (192.0.2.x is a documentation address)
    port: 80                  # HTTP port of its ONVIF device service (/onvif/device_service)
    credentials_file: /etc/ptz/cam1.cred   # "user:password" (chmod 600); '' = take them from
                                           # the environment variable PTZ_ONVIF_CREDENTIALS
    profile_token: ''         # media profile to drive; '' = the first one with a PTZ configuration
    poll_rate: 5.0            # Hz of GetStatus and ptz/state

    # ---- calibration: generic x, y in [-1, 1] and zoom in [0, 1] to REP 103 --------------------
    pan_at_x_minus1: 3.141592653589793    # rad of pan at x = -1 (swap with the next to invert pan)
    pan_at_x_plus1: -3.141592653589793    # rad of pan at x = +1 (here x grows clockwise, to the right)
    tilt_at_y_minus1: -1.5707963267948966 # rad of tilt at y = -1
    tilt_at_y_plus1: 1.5707963267948966   # rad of tilt at y = +1
    pan_speed_at_1: 0.17453292519943295   # rad/s at generic pan velocity 1 (time a sweep)
    tilt_speed_at_1: 0.17453292519943295  # rad/s at generic tilt velocity 1
    zoom_factor_points: [1.0, 30.0]       # magnification at the generic zooms of zoom_norm_points
                                          # (default 0 and 1: wide and tele)

    # ---- limits: nothing commands the camera beyond them ---------------------------------------
    pan_min: -2.9670597283903604    # rad (-170 deg)
    pan_max: 2.9670597283903604     # rad (+170 deg)
    tilt_min: -0.5235987755982988   # rad (-30 deg)
    tilt_max: 0.5235987755982988    # rad (+30 deg)

    # ---- where the camera stands (the planner fuses cameras in this world frame) --------------
    mount_x: 40.0             # m
    mount_y: 0.0              # m
    mount_z: 6.0              # m above the ground (pole height)
    mount_yaw: 0.0            # rad: world yaw of pan 0, counter-clockwise from +x
