# Paper figure 9: three targets spread along the border, one in front of each camera. The planner should give each camera its own.
name: figure9_spread
cameras:
- id: cam0
  position: [-150.0, 0.0]
  height: 6.0
  mount_yaw: 1.5707963267948966
  pan: 0.0
  tilt: -0.03490658503988659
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
  pan: 0.0
  tilt: -0.03490658503988659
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
  pan: 0.0
  tilt: -0.03490658503988659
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
  position: [-150.0, 120.0]
  heading: 0.0
  speed: 0.0
  size: [0.5, 0.5, 1.7]
  difficulty: 0.4
  appearance:
    color: [220, 40, 40]
    texture: 0
- id: 1
  class_name: person
  position: [0.0, 140.0]
  heading: 0.0
  speed: 0.0
  size: [0.5, 0.5, 1.7]
  difficulty: 0.4
  appearance:
    color: [40, 80, 220]
    texture: 1
- id: 2
  class_name: person
  position: [150.0, 110.0]
  heading: 0.0
  speed: 0.0
  size: [0.5, 0.5, 1.7]
  difficulty: 0.4
  appearance:
    color: [240, 200, 40]
    texture: 2
occluders: []
visibility_km: .inf
bounds: [-300.0, -20.0, 300.0, 320.0]
dt: 0.1
description: 'Paper figure 9: three targets spread along the border, one in front
  of each camera. The planner should give each camera its own.'
