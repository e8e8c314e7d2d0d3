width: 640
height: 480
fx: 525.5
fy: 524.25
cx: 319.75
cy: 241.125
distortion_model: opencv
distortion: [0.1, -0.2, 0.001, 0.002, 0.05]
