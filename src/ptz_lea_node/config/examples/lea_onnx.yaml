# Example: the LEA of one camera's LCU on a real camera, with an ONNX detector on its video.
# Copy it, point `onnx_weights` at your model (exported with `onnx_input_size`), then start the
# LCU with it:
#
#   cp install/ptz_lea_node/share/ptz_lea_node/config/examples/lea_onnx.yaml cam0_lea.yaml
#   scripts/launch_lcu.sh --driver pelco --camera cam0 --driver-params cam0_pelco.yaml \
#     --lea-params cam0_lea.yaml
#
# The camera's video must be published on /<cam>/image_raw by a camera driver of your choice;
# until frames arrive the LEA warns "blind: nothing on /cam0/image_raw" on its log and on
# /diagnostics. A file needs only what differs from the defaults: every parameter left out keeps
# the value that config/lea_node.yaml documents. One file can serve every camera; a section
# /cam1/lea_node: instead of /**: reaches cam1's LEA only.
/**:
  ros__parameters:
    # ---- the detector: change onnx_weights first --------------------------------------------
    detector_backend: onnx    # onnx: a YOLO model on image_raw (hog: OpenCV's people detector,
                              # no model needed; sim: only with a simulator)
    onnx_weights: /opt/ptz/models/yolov8n.onnx   # your model file (a missing one stops the node
                                                 # with a clear error)
    onnx_format: yolov8       # yolov8 (1, 4+C, N) | yolox (decoded (1, N, 5+C)) | yolox_raw (grids)
    onnx_input_size: [640, 640]   # [height, width] the model was exported with
    score_threshold: 0.25     # detections below this confidence are dropped
    image_qos: reliable       # reliable, or sensor_data for a camera driver that publishes best
                              # effort (a reliable subscription does not match it: no frames)

    # ---- behaviour ----------------------------------------------------------------------------
    policy: rule              # rule (centre, then zoom; the best on the frame clock, see README)
                              # | trained (the shipped network)
    success_threshold: 0.9    # confidence a target must reach on confirm_frames frames: done
    standalone: true          # enhance on its own when no planner (GCU) is heard
    standalone_timeout: 5.0   # s without /gpa/assignments before that
    input_timeout: 3.0        # s without a frame before the LEA warns that it is blind
