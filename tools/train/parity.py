#!/usr/bin/python3
"""Checks shipped models against their manifests: each ONNX file loads in cv2.dnn (the importer the C++
library uses), is at most 8 MB, and reproduces torch's output on the manifest's reference image
(<name>.parity.png -> <name>.parity.bin) within 1e-4 + 1e-4 |torch| at every value (1e-4 absolute near
the decision threshold), with the preprocessing the manifest states; the decisions also match
<name>.parity_mask.png.

  /usr/bin/python3 tools/train/parity.py models/*.json
Exit status 1 when any model fails.
"""

import json
import os
import sys

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from onnx_export import ABSOLUTE_TOLERANCE, RELATIVE_TOLERANCE, parity, run_opencv  # noqa: E402

MAX_BYTES = 8 * 1000 * 1000


def preprocess(bgr, manifest):
    """The manifest's input recipe applied to an 8-bit BGR image of the network's input size."""
    spec = manifest["input"]
    height, width = spec["shape"][2:]
    if bgr.shape[:2] != (height, width):
        raise ValueError(f"parity image is {bgr.shape[1]}x{bgr.shape[0]}, the network takes {width}x{height}")
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB).astype(np.float32) / 255.0
    mean = np.array(spec["normalisation"]["mean"], dtype=np.float32)
    std = np.array(spec["normalisation"]["std"], dtype=np.float32)
    return ((rgb - mean) / std).transpose(2, 0, 1)[None].astype(np.float32)


def check(manifest_path):
    folder = os.path.dirname(os.path.abspath(manifest_path))
    with open(manifest_path) as f:
        manifest = json.load(f)
    onnx_path = os.path.join(folder, manifest["onnx"])
    reference = manifest["parity"]
    size = os.path.getsize(onnx_path)
    bgr = cv2.imread(os.path.join(folder, reference["image"]), cv2.IMREAD_COLOR)
    scores = run_opencv(onnx_path, preprocess(bgr, manifest))
    expected = np.fromfile(os.path.join(folder, reference["scores"]), dtype="<f4").reshape(reference["scores_shape"])
    if scores.shape != expected.shape:
        return False, f"output shape {scores.shape}, manifest says {expected.shape}"
    difference, ratio = parity(expected, scores)
    if manifest["output"]["kind"] == "logit":
        reject = scores[0, 0] > 0
    else:
        reject = np.isin(scores[0].argmax(axis=0), manifest["output"]["reject_classes"])
    mask = cv2.imread(os.path.join(folder, reference["mask"]), cv2.IMREAD_GRAYSCALE)
    mask_mismatch = int(((mask == 255) != reject).sum())
    ok = ratio <= 1 and size <= MAX_BYTES and mask_mismatch == 0
    return ok, (f"{size / 1e6:.2f} MB, max |cv2.dnn - torch| = {difference:.3g} ({ratio:.3f} of the bound "
                f"{ABSOLUTE_TOLERANCE} + {RELATIVE_TOLERANCE} |torch|), mask pixels differing: {mask_mismatch}")


def main(paths):
    if not paths:
        print(__doc__)
        return 2
    failures = 0
    for path in paths:
        ok, message = check(path)
        failures += not ok
        print(f"{'ok  ' if ok else 'FAIL'} {os.path.basename(path)}: {message}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
