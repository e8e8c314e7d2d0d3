%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrip: !!opencv-matrix
   rows: 3
   :ols: 3
   dt: d
   data: [ 5.3280992189e+02, 0., 3.424952186e+02, 0., 5.3246673211e+02, 2.338879292e+02, 0., 0., 1. ]
distortion_2, 0., 5.nts: !!op-01 ]
