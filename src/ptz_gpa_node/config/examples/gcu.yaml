# Example: the planner of the GCU for the cameras of several LCUs. Copy it, list your cameras,
# then start it:
#
#   cp install/ptz_gpa_node/share/ptz_gpa_node/config/examples/gcu.yaml gcu.yaml
#   scripts/launch_gcu.sh --params gcu.yaml
#
# The LCUs and the GCU must hear each other: on a network set ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
# and the same ROS_DOMAIN_ID on every host (README, "Running on real cameras"). A file needs only
# what differs from the defaults: every parameter left out keeps the value that config/gpa.yaml
# documents. Units are REP 103 (m, s).
/**:
  ros__parameters:
    camera_ids: [cam0, cam1]  # one per LCU (its --camera): /<id>/ptz/state, detections, lea/status
    weights: ''               # '' = the planner weights shipped in ptz_gpa_node (gpa.pt)
    max_range: 350.0          # m: a target farther than this from a camera's mount is not its task
    stale_timeout: 1.5        # s without a camera's topics before it is planned without (raise it
                              # on a slow network)
    republish_period: 1.0     # s between re-sends of the standing decision; an LEA that hears
                              # none for its standalone_timeout (5 s) enhances on its own
