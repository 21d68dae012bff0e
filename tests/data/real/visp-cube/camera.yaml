%YAML:1.0
# visp-cube: intrinsics nominal: ViSP's default camera for its 384x288 sequences (vpCameraParameters), not a calibration; no distortion model is known.
Camera.width: 384
Camera.height: 288
Camera.fx: 600.000000
Camera.fy: 600.000000
Camera.cx: 192.000000
Camera.cy: 144.000000
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.fps: 25.0
Camera.RGB: 1
