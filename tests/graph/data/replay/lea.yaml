/**:
  ros__parameters:
    status_rate: 0.1
    policy: "trained"
