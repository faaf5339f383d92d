# gpa_node parameters (ros2 run ptz_gpa_node gpa_node --ros-args
#   --params-file install/ptz_gpa_node/share/ptz_gpa_node/config/gpa.yaml).
# Every value here is the default; units are REP 103 (m, s). README.md explains each.
/**:
  ros__parameters:
    camera_ids: [cam0, cam1, cam2]  # cameras planned; each one's /<id>/ptz/state, /<id>/detections, /<id>/lea/status
    weights: ''                # '' = the package's weights/gpa.pt (the pair planner, seed 2); a bare file name = one of the package's shipped weights (gpa_s3.pt: the paper's DQN); else a path
    feature_dim: 128           # appearance feature length of the detections (lea_node feature_dim); 0 = the first heard

    # --- when to decide (paper figure 4) ----------------------------------------------------
    decide_on_finished: 1      # decide once this many working LEAs reported DONE / LOST / FAILED (or IDLE after a task)
    min_decision_interval: 0.5  # s: never two decisions closer than this
    max_decision_period: 20.0  # s: decide at the latest after this long (the training env's max_step_time)
    idle_decision_period: 1.0  # s: decide this often while no camera has a task
    republish_period: 1.0      # s between re-sends of the standing decision (LEAs go standalone after 5 s of silence)
    check_rate: 10.0           # Hz of the decision-trigger check

    # --- inputs -------------------------------------------------------------------------------
    stale_timeout: 1.5         # s without an accepted message on one of a camera's topics: it is planned without
    stamp_tolerance: 0.5       # s a message stamp may be ahead of this node's clock (clock skew)
    warn_hold: 10.0            # s /diagnostics stays WARN after a bad input

    # --- planner (settings the weights do not fix) -------------------------------------------
    max_range: 350.0           # m: a target farther than this from a mount is infeasible for that camera
    neighbours_k: 2            # camera-camera edges: the k nearest mounts of each camera ...
    neighbour_radius: 0.0      # ... plus every mount within this (m; 0 = none)
    cam_target_k: 0            # > 0: camera-target message edges only to the k nearest feasible targets (dense scenes); 0 = all
    max_coast: 30.0            # s a global target nobody sees is remembered
    decode: per_camera         # per_camera: each free camera takes its own argmax of Q (the paper's
                               # eq. 6; two may pick one target) | joint: one assignment of best total
                               # Q over the free cameras (the Hungarian solver on the learned Q)

    # --- restart --------------------------------------------------------------------------------
    state_file: ''             # checkpoint (tracker and decision step) written after every decision and resumed from at start, so a restarted planner keeps the targets' ids; '' = off
    resume_max_age: 30.0       # s: a checkpoint older than this is not resumed from (its tracks would have expired)
