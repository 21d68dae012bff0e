#!/usr/bin/python3
"""Domain randomisation of the underwater world: prints the maskslam-synth flags of one training
sequence, drawn from its seed (Python's random, stable across versions, so a seed always gives the same
flags). The real look with every effect's strength drawn afresh per sequence, so the network sees water
from clear to turbid, with and without caustics, snow, noise, blur, colour drift, compression, telemetry
text and vignetting, and moving-object shares from few to many.

  tools/train/underwater_looks.py SEED     ->  --look real --turbidity ... --dynamic-fraction ...
"""

import math
import random
import sys


def flags(seed):
    r = random.Random(seed)
    out = ["--look", "real",
           "--turbidity", f"{math.exp(r.uniform(math.log(0.6), math.log(4.0))):.2f}",
           "--caustics", f"{r.uniform(0.0, 1.0):.2f}",
           "--marine-snow", str(r.randrange(0, 5001, 50)),
           "--noise", f"{r.uniform(0.0, 8.0):.1f}",
           "--defocus", f"{r.uniform(0.0, 2.5):.1f}",
           "--gain", f"{r.uniform(0.0, 0.4):.2f}",
           "--white-balance", f"{r.uniform(0.0, 0.2):.2f}",
           "--jpeg", str(0 if r.random() < 0.2 else r.randrange(30, 96)),
           "--dynamic-fraction", f"{r.uniform(0.05, 0.5):.2f}"]
    if r.random() < 0.3:
        out.append("--no-motion-blur")
    else:
        out += ["--exposure", f"{r.uniform(0.2, 1.0):.2f}"]
    if r.random() < 0.5:  # real photographs carry no telemetry text
        out.append("--no-overlay")
    if r.random() < 0.5:
        out.append("--no-vignetting")
    return out


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    print(" ".join(flags(int(sys.argv[1]))))
