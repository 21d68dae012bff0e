#!/usr/bin/python3
"""Domain randomisation of the driving world: prints the maskslam-synth flags of one training sequence,
drawn from its seed (Python's random, stable across versions). Every surface is textured with real
photographs (--photos), replacing the world's own colours in most sequences, so that the network cannot
tell a car from a facade by its paint and has to learn shapes and places; over that the real look's camera
with every strength drawn afresh, cloud shadows, viewpoints from above, and moving-object shares and counts
from few to many.

  tools/train/driving_looks.py SEED PHOTOS  ->  --look real --photos PHOTOS ... --dynamic-fraction ...

PHOTOS is what maskslam-synth's --photos takes: `paste -sd, tools/train/photos.txt` gives the list that
docs/training.md's experiment used ("ICNet on photographed surfaces").
"""

import random
import sys


def flags(seed, photos):
    r = random.Random(seed)
    out = ["--look", "real",
           "--photos", photos,
           "--photo-strength", f"{r.uniform(0.5, 1.0):.2f}",
           "--noise", f"{r.uniform(0.0, 6.0):.1f}",
           "--defocus", f"{r.uniform(0.0, 1.5):.1f}",
           "--gain", f"{r.uniform(0.0, 0.4):.2f}",
           "--white-balance", f"{r.uniform(0.0, 0.15):.2f}",
           "--jpeg", str(0 if r.random() < 0.2 else r.randrange(30, 96)),
           "--cloud-shadows", f"{r.uniform(0.0, 1.0):.2f}",
           "--dynamic-fraction", f"{r.uniform(0.05, 0.45):.2f}"]
    if r.random() < 0.75:
        out.append("--photo-replace")
    if r.random() < 0.3:
        out.append("--no-motion-blur")
    else:
        out += ["--exposure", f"{r.uniform(0.1, 0.8):.2f}"]
    if r.random() < 0.5:
        out.append("--no-vignetting")
    # Half the sequences look down from above the car (a mast, a bus, a building), a third of those from a
    # camera that stands still, so people and cars are also seen small and from above, on lawn and road.
    if r.random() < 0.5:
        out += ["--camera-offset", f"0,{-r.uniform(2.0, 8.0):.2f},0", "--camera-pitch", f"{r.uniform(10.0, 40.0):.1f}"]
        if r.random() < 1.0 / 3.0:
            out += ["--camera-speed", "0"]
    out += ["--objects", str(r.randrange(4, 17))]
    return out


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    print(" ".join(flags(int(sys.argv[1]), sys.argv[2])))
