# Demo scene for scripts/demo.sh and the node tests.
name: demo_three_cameras
cameras:
- id: cam0
  position: [-150.0, 0.0]
  height: 6.0
  mount_yaw: 1.5707963267948966
  pan: -0.079852
  tilt: -0.035233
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
  pan: 0.259069
  tilt: -0.034153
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
  pan: 0.11447
  tilt: -0.019809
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
  class_name: vehicle
  position: [110.765, 156.433]
  heading: 2.492655
  speed: 0.0
  size: [4.459, 1.784, 1.486]
  difficulty: 0.334
  appearance:
    color: [193, 80, 207]
    texture: 0
- id: 1
  class_name: person
  position: [-153.44, 46.149]
  heading: 0.816295
  speed: 0.0
  size: [0.534, 0.534, 1.815]
  difficulty: 0.47
  appearance:
    color: [159, 162, 57]
    texture: 4
- id: 2
  class_name: vehicle
  position: [62.36, 175.424]
  heading: 0.061939
  speed: 0.0
  size: [4.244, 1.698, 1.415]
  difficulty: 0.653
  appearance:
    color: [47, 195, 189]
    texture: 2
occluders:
- kind: tree
  position: [40.0, 60.0]
  height: 9.0
  radius: 3.0
- kind: building
  position: [-120.0, 150.0]
  height: 6.0
  size: [14.0, 8.0]
  yaw: 0.4
visibility_km: .inf
bounds: [-400.0, -20.0, 400.0, 320.0]
dt: 0.1
description: 'Demo: three poles along the border, three static targets, a tree and a barn.'
