# lea_node parameters (ros2 run ptz_lea_node lea_node --ros-args -r __ns:=/cam0
#   --params-file install/ptz_lea_node/share/ptz_lea_node/config/lea_node.yaml).
# Every value here is the default; units are REP 103 (rad, s).
/**:
  ros__parameters:
    camera_id: ''              # camera whose Assignment rows this LEA takes; '' = the namespace (cam0)

    # --- detector -----------------------------------------------------------------------
    detector_backend: sim      # sim: the simulator's modelled detections (sim/detections)
                               # onnx: a YOLOv8 / YOLOX ONNX model on image_raw (onnxruntime, CPU)
                               # hog: OpenCV's built-in HOG people detector on image_raw
    score_threshold: 0.25      # detections below this confidence are dropped
    onnx_weights: ''           # path to the .onnx file (onnx backend; required there)
    onnx_format: yolov8        # yolov8 (1, 4+C, N) | yolox (decoded (1, N, 5+C)) | yolox_raw (grid outputs)
    onnx_input_size: [640, 640]  # [height, width] the model was exported with (multiples of 32)
    nms_iou: 0.45              # onnx: IoU above which the lower-scored box of a class is dropped
    hog_hit_threshold: 0.0     # hog: SVM margin a window needs
    image_qos: reliable        # image_raw subscription: reliable (lost fragments of a large image
                               # are repaired; best effort lost about half of 640x360 frames here)
                               # | sensor_data (best effort: for a camera driver that publishes
                               # best effort, which a reliable subscription does not match)

    # --- policy and task ----------------------------------------------------------------
    policy: trained            # trained (the shipped weights) | rule (centre, then zoom)
                               # | rule_compound (the rule, zooming while it centres)
                               # | menu_random (a random rule-menu entry per decision: a baseline)
                               # | zoom_only (zoom in/out, never pan or tilt: a baseline) | noop
    policy_weights: ''         # '' = ptz_lea_node/weights/lea.pt inside the package; a dqn
                               # (duration grid), pdqn (continuous duration) or menu (picks a
                               # variant of the rule controller per decision) file, told by its kind
    durations: [0.2, 0.5, 1.0, 2.0]  # s, the action-duration grid of dqn / menu weights (must match
                               # them); pdqn weights need its first and last value as their range
    success_threshold: 0.9       # success rule: observed confidence a frame must reach (the paper's VERA threshold)
    confirm_frames: 3          # success rule: DONE after this many consecutive decision frames at
                               # success_threshold; a frame without the target resets the count
    max_steps: 40              # actions per task before FAILED
    search_steps: 8            # search moves around the bearing before LOST
    search_pattern: wide       # wide: out to 1.2 search views from the bearing, each point once;
                               # centred: nearer points, back to the bearing half-way
    search_dwell: 0.0          # s to watch a search point once there, the head keeping pace with
                               # the target's predicted motion (hidden, not gone); 0: move on at once
    search_follow: 0.0         # s past its last sighting that a lost moving target's apparent
                               # motion carries the search; 0: search around where it was lost
    budget: all                # what max_steps counts: all (every command: slews, search moves,
                               # waits for a missing target, the policy's actions) or policy (its
                               # actions only; search_steps and lost_after still bound the rest)
    lost_after: 3              # frames without the target while enhancing before searching again
    rule_zoom_time: 3.5        # s, the rule policy's assumed zoom_min -> zoom_max time

    # --- finding the target (feature comparator) ---------------------------------------
    position_gate: 0.06        # rad: a detection further than this from the assigned bearing is not it
    appearance_weight: 0.6     # share of appearance (vs position) in the match score
    min_appearance: 0.35       # cosine to the assignment's feature below which a detection is not the target
    feature_dim: 128           # appearance feature length published in detections (0 = native 68)

    # --- timing -------------------------------------------------------------------------
    settle_time: 0.2           # s after a velocity command ends before the next decision
    keepalive_period: 0.15     # s between re-sends of a running velocity move with its remaining
                               # duration (receivers stop a move after 0.5 s without commands); 0 = off
    slew_timeout: 45.0         # s an absolute move may take before the LEA decides anyway
    sync_timeout: 0.3          # s to wait for the image that goes with a sim detection frame
    input_timeout: 3.0         # s without a message on the detector's input (sim/detections, or
                               # image_raw for onnx/hog) before the LEA warns that it is blind:
                               # once on its log, and on /diagnostics for as long as it lasts
                               # (raise it for a lock-step simulator that is stepped slowly)
    status_rate: 2.0           # Hz of lea/status heartbeats (also published on every decision)

    # --- standalone mode (no GPA) -------------------------------------------------------
    standalone: true           # enhance the lowest-confidence target in view when no GPA is heard
    standalone_timeout: 5.0    # s without any /gpa/assignments before standalone mode starts
    standalone_hold: 2.0       # s an enhanced view is held before returning to the home view

    # --- giving the view back (planner mode) ---------------------------------------------
    patrol: 'off'              # once a task is DONE, LOST or FAILED, or the GPA sends no target,
                               # the head returns to its patrol pose so that the other targets
                               # come back into the picture: 'start' = the pose of the first
                               # ptz/state (the wide start view), 'fixed' = patrol_pan/tilt/zoom,
                               # 'off' = hold the view the task left. Off by default: measured
                               # on the base suite with Hungarian it lowered ACR_time and VERA
                               # (README, known limits)
    patrol_pan: 0.0            # rad, the 'fixed' patrol pose (clamped to the head's limits)
    patrol_tilt: 0.0           # rad
    patrol_zoom: 1.0           # magnification
