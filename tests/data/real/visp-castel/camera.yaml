%YAML:1.0
# visp-castel: intrinsics calibrated: ViSP-images mbt-depth/castel/chateau.xml; no distortion model is known.
Camera.width: 320
Camera.height: 240
Camera.fx: 307.583740
Camera.fy: 307.583771
Camera.cx: 155.844498
Camera.cy: 121.468689
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.fps: 25.0
Camera.RGB: 1
