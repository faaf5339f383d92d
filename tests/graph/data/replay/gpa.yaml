/**:
  ros__parameters:
    use_sim_time: true
    stale_timeout: 15.0
    stamp_tolerance: 5.0
    weights: "gpa_s3.pt"
