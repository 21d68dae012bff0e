%YAML:1.0
# kivy-city: intrinsics nominal: a 53-degree horizontal field of view, not a calibration; no distortion model is known.
Camera.width: 360
Camera.height: 202
Camera.fx: 360.000000
Camera.fy: 360.000000
Camera.cx: 179.500000
Camera.cy: 100.750000
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.fps: 25.0
Camera.RGB: 1
