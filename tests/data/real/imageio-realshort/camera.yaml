%YAML:1.0
# imageio-realshort: intrinsics nominal: a 53-degree horizontal field of view, not a calibration; no distortion model is known.
Camera.width: 320
Camera.height: 240
Camera.fx: 320.000000
Camera.fy: 320.000000
Camera.cx: 159.500000
Camera.cy: 119.500000
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.fps: 30.0
Camera.RGB: 1
