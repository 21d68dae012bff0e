%YAML:1.0
# opencv-vtest-still: intrinsics nominal: a 53-degree horizontal field of view, not a calibration; no distortion model is known.
Camera.width: 384
Camera.height: 288
Camera.fx: 384.000000
Camera.fy: 384.000000
Camera.cx: 191.500000
Camera.cy: 143.500000
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.fps: 10.0
Camera.RGB: 1
