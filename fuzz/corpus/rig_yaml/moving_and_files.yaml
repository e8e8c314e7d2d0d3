format_version: 1
cameras:
  - name: wrist
    intrinsics_file: intrinsics.yaml
    depth_scale_m: 0.001
    world_from_camera_file: poses.txt
  - name: front
    width: 64
    height: 48
    fx: 50
    fy: 50
    cx: 32
    cy: 24
    distortion_model: opencv
    distortion: [0.1, -0.01, 0, 0, 0]
    world_from_camera:
      - [1, 0, 0, 0]
      - [0, 1, 0, 0]
      - [0, 0, 1, 1]
      - [0, 0, 0, 1]
