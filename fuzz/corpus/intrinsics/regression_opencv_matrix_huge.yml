%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows:@ 3
   cols: 3
   dt: d
   data: [ 5.3280992189e+02, 0., 3.424952186e+02, 0., 5.3293346422e+02, 2.338879292e+02, 0., 0., 1. ]
distortiocf_onfeicients: !01 ]
