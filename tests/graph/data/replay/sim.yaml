/**:
  ros__parameters:
    lockstep: true
    image_width: 320
    image_height: 180
