# Parameters of sim_node (ptz_sim_node). Run with:
#   install/ptz_sim_node/lib/ptz_sim_node/sim_node --ros-args --params-file <this file>
# Topics per camera /<camera_prefix><cam_id>/: image_raw, camera_info, ptz/state, joint_states,
# sim/detections (published); ptz/cmd (subscribed). Global: /sim/truth, /sim/metrics,
# /diagnostics; services /sim/load_scenario, /sim/reset, /sim/step, /sim/set_mode.
sim_node:
  ros__parameters:
    # Shipped scenario name (demo, single_camera, complex_example), a YAML file path, or
    # suite:<base|complex|scale>:<seed>:<index> for a generated one.
    scenario: demo
    # Seed of the detector noise stream at start (/sim/reset and /sim/load_scenario take their own).
    seed: 0
    # Seconds of simulated time per tick; 0 = the scenario's dt (0.1 s in all shipped scenarios).
    dt: 0.0
    # Ticks per wall-clock second in real-time mode; 0 = 1/dt, i.e. simulated time runs at wall time.
    rate_hz: 0.0
    # Start in lock-step mode: the world advances only on /sim/step calls and publishes after each.
    lockstep: false
    # Size of published images, camera_info and detection boxes; 0 and 0 = each camera's image_size.
    image_width: 0
    image_height: 0
    # Render and publish image_raw (only while someone subscribes); camera_info is always published.
    publish_images: true
    # Publish images every n-th tick only (rendering costs ~2 ms per 640x360 frame and camera).
    image_every: 1
    # Prefix of camera namespaces: topics are /<camera_prefix><cam_id>/..., e.g. "sim_" -> /sim_cam0/.
    camera_prefix: ''
    # Rate of /diagnostics in Hz (wall clock); 0 disables it.
    diagnostics_hz: 1.0
    # s: in real-time mode a velocity move stops when no ptz/cmd arrived for this long, even
    # inside its duration - the same deadman as the hardware drivers, so commanders re-send
    # (every <= 0.2 s) exactly as they must on real heads. 0 = off. Not applied in lock-step.
    command_timeout: 0.5
    # The success rule (ptz_common.success.SuccessRule) behind /sim/metrics VERA and
    # /sim/truth enhanced: observed confidence >= success_threshold on confirm_frames
    # consecutive frames (ticks) of one camera. The noise-free variant is published beside it.
    success_threshold: 0.9
    confirm_frames: 3
