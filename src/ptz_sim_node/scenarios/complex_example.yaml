# complex suite, seed 0, index 80: moving targets, occluders, haze.
name: complex_example
cameras:
- id: cam0
  position: [-150.0, 0.0]
  height: 6.0
  mount_yaw: 1.5707963267948966
  pan: -0.273129
  tilt: -0.065547
  zoom: 1.0
  pan_limits: [-3.0543261909900767, 3.0543261909900767]
  tilt_limits: [-0.6108652381980153, 0.6108652381980153]
  max_pan_rate: 0.17453292519943295
  max_tilt_rate: 0.17453292519943295
  zoom_limits: [1.0, 30.0]
  zoom_time: 3.5
  hfov_wide: 1.0471975511965976
  hfov_tele: 0.03848526714759594
  sensor_size: [1920, 1080]
  image_size: [640, 360]
- id: cam1
  position: [0.0, 0.0]
  height: 6.0
  mount_yaw: 1.5707963267948966
  pan: 0.348542
  tilt: -0.048765
  zoom: 1.0
  pan_limits: [-3.0543261909900767, 3.0543261909900767]
  tilt_limits: [-0.6108652381980153, 0.6108652381980153]
  max_pan_rate: 0.17453292519943295
  max_tilt_rate: 0.17453292519943295
  zoom_limits: [1.0, 30.0]
  zoom_time: 3.5
  hfov_wide: 1.0471975511965976
  hfov_tele: 0.03848526714759594
  sensor_size: [1920, 1080]
  image_size: [640, 360]
- id: cam2
  position: [150.0, 0.0]
  height: 6.0
  mount_yaw: 1.5707963267948966
  pan: 0.221235
  tilt: -0.061545
  zoom: 1.0
  pan_limits: [-3.0543261909900767, 3.0543261909900767]
  tilt_limits: [-0.6108652381980153, 0.6108652381980153]
  max_pan_rate: 0.17453292519943295
  max_tilt_rate: 0.17453292519943295
  zoom_limits: [1.0, 30.0]
  zoom_time: 3.5
  hfov_wide: 1.0471975511965976
  hfov_tele: 0.03848526714759594
  sensor_size: [1920, 1080]
  image_size: [640, 360]
targets:
- id: 0
  class_name: person
  position: [-59.077, 149.913]
  heading: 2.248943
  speed: 0.594
  size: [0.537, 0.537, 1.826]
  difficulty: 0.394
  appearance:
    color: [140, 182, 9]
    texture: 4
- id: 1
  class_name: person
  position: [-36.095, 35.882]
  heading: 2.510527
  speed: 0.0
  size: [0.477, 0.477, 1.623]
  difficulty: 0.416
  appearance:
    color: [20, 205, 88]
    texture: 1
- id: 2
  class_name: vehicle
  position: [-77.813, 141.608]
  heading: 0.564263
  speed: 0.0
  size: [4.402, 1.761, 1.467]
  difficulty: 0.864
  appearance:
    color: [43, 75, 146]
    texture: 5
- id: 3
  class_name: person
  position: [127.664, 158.688]
  heading: -0.43496
  speed: 0.653
  size: [0.487, 0.487, 1.656]
  difficulty: 0.795
  appearance:
    color: [167, 16, 79]
    texture: 5
occluders:
- kind: tree
  position: [-67.168, 160.188]
  height: 7.119
  radius: 3.342
- kind: tree
  position: [166.614, 143.11]
  height: 9.327
  radius: 3.204
- kind: tree
  position: [77.323, 136.202]
  height: 10.625
  radius: 3.526
- kind: building
  position: [-263.681, 119.02]
  height: 4.503
  size: [17.319, 6.894]
  yaw: -2.834821
- kind: rock
  position: [-163.273, 61.385]
  height: 1.001
  radius: 1.261
- kind: building
  position: [235.286, 74.903]
  height: 5.057
  size: [17.605, 5.161]
  yaw: -2.244422
- kind: tree
  position: [138.963, 97.224]
  height: 11.377
  radius: 2.385
- kind: building
  position: [112.043, 174.481]
  height: 8.187
  size: [16.603, 7.28]
  yaw: -1.864304
- kind: tree
  position: [144.405, 43.762]
  height: 9.947
  radius: 2.84
- kind: building
  position: [87.163, 132.074]
  height: 4.55
  size: [10.986, 9.225]
  yaw: 0.235813
- kind: tree
  position: [309.885, 136.601]
  height: 10.53
  radius: 2.113
visibility_km: 21.733   # was visibility 0.964 (3.912 * 0.2 km / (1 - 0.964))
bounds: [-400.0, -20.0, 400.0, 320.0]
dt: 0.1
description: 3 cameras, 4 targets, moving, 11 occluders
