%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 5.3280992189e+02, 0., 3.424952186e+02, 0., 5.3293346422e+02, 2.338879292e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -2.8e-01, 2.5e-02, 1.2e-03, -1.3e-04, 1.6e-01 ]
