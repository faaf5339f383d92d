# Example: the Pelco-D driver of one camera's LCU (a head on an RS-485 adapter). Copy it, set
# `port` (and `address` / `baudrate` to what the head is set to), then start the LCU:
#
#   cp install/ptz_pelco_driver/share/ptz_pelco_driver/config/examples/lcu_pelco.yaml cam0_pelco.yaml
#   scripts/launch_lcu.sh --driver pelco --camera cam0 --driver-params cam0_pelco.yaml \
#     --lea-params cam0_lea.yaml        # from ptz_lea_node's config/examples/lea_onnx.yaml
#
# A file needs only what differs from the defaults: every parameter left out keeps the value
# that config/pelco_driver_node.yaml documents. The values below are those of the emulated head
# (pelco_emulator), which is also the paper's camera; measure your own head's (calibration:
# src/ptz_pelco_driver/README.md, "Wiring a real Pelco-D head"). Units are REP 103: rad, rad/s,
# pan + counter-clockwise seen from above, tilt + up, zoom = optical magnification.
/**:
  ros__parameters:
    # ---- the link: change these first ------------------------------------------------------
    port: /dev/ttyUSB0        # the adapter; better its stable name from `ls /dev/serial/by-id/`
    baudrate: 2400            # as set on the head (2400 is Pelco-D's default, 4800/9600 common);
                              # a mismatch shows as STALE "no pan/tilt/zoom reply" on a real head
    address: 1                # the head's Pelco-D address, 1..255 (DIP switches or OSD menu)
    poll_rate: 4.0            # Hz of position queries and ptz/state (each poll costs 6 frame times)

    # ---- calibration: which way the head counts, and where its zero is ------------------------
    pan_inverted: true        # the head's pan grows clockwise seen from above (upright heads do)
    tilt_inverted: false      # the head's tilt grows upwards (true for heads that count downwards)
    pan_offset: 0.0           # rad: REP 103 pan when the head reports 0 (minus the published pan
                              # while the head looks along the mount's reference heading)
    tilt_offset: 0.0          # rad: REP 103 tilt when the head reports 0 (levelled head)
    speed_index_points: [1.0, 63.0]                            # speed bytes you timed ...
    pan_speed_points: [0.0017453292519943296, 0.17453292519943295]   # ... their pan rad/s (0.1, 10 deg/s)
    tilt_speed_points: [0.0017453292519943296, 0.17453292519943295]  # ... and tilt rad/s
    zoom_factor_points: [1.0, 30.0]   # magnification at the raw lens positions of zoom_raw_points
                                      # (default 0 and 65535: wide and tele)

    # ---- limits: a little inside the head's hard stops; nothing commands beyond them ----------
    pan_min: -2.9670597283903604    # rad (-170 deg)
    pan_max: 2.9670597283903604     # rad (+170 deg)
    tilt_min: -0.5235987755982988   # rad (-30 deg)
    tilt_max: 0.5235987755982988    # rad (+30 deg)
    max_pan_rate: 0.17453292519943295    # rad/s (10 deg/s), also capped by the speed table
    max_tilt_rate: 0.17453292519943295   # rad/s

    # ---- where the camera stands (the planner fuses cameras in this world frame) --------------
    mount_x: 0.0              # m
    mount_y: 0.0              # m
    mount_z: 6.0              # m above the ground (pole height)
    mount_yaw: 0.0            # rad: world yaw of pan 0, counter-clockwise from +x
