%YAML:1.0
# visp-mbt-cube: intrinsics calibrated: ViSP-images mbt/cube.xml; no distortion model is known.
Camera.width: 320
Camera.height: 240
Camera.fx: 273.868379
Camera.fy: 271.037203
Camera.cx: 169.101850
Camera.cy: 117.004167
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.fps: 25.0
Camera.RGB: 1
