#!/usr/bin/python3
"""Chooses the decision threshold of a one-logit model on validation sequences and scores it on held-out
ones, with the masks made as OnnxSegmenter makes them (cv2.dnn on the exported file, logits resized
bilinearly to the frame, rejected where sigmoid(logit) > threshold). The threshold is picked by the mean
per-image IoU on the validation frames only; the test frames are scored once at it and once at 0.5.

  /usr/bin/python3 tools/train/threshold.py models/underwater_fcn8s_small.json \\
      --validation DATA/underwater/seed301 DATA/underwater/seed305 ... --test DATA/underwater/seed351 ...

The chosen value is what OnnxSegmenter::Options::threshold takes; the shipped manifests do not carry it.
"""

import argparse
import json
import math
import os
import sys

import cv2

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from architectures import ARCHITECTURES  # noqa: E402
from datasets import load_frame_labels  # noqa: E402
from metrics import summarise  # noqa: E402
from onnx_export import run_opencv  # noqa: E402
from train import load_all, to_input  # noqa: E402

# Probabilities 0.05, 0.10, ..., 0.95: finer steps would tune to the validation frames' noise.
CANDIDATES = [round(0.05 * i, 2) for i in range(1, 20)]
SCORES = ("iou", "dice", "pixel_accuracy", "pooled_iou", "mean_iou_reject_and_keep")


def frame_logits(manifest, onnx_path, folders):
    """cv2.dnn's logits resized to each frame, and the frames' reject masks."""
    arch = ARCHITECTURES[manifest["architecture"]]
    height, width = manifest["input"]["shape"][2:]
    images, _ = load_all(folders, (width, height), "binary", 1)
    scores = run_opencv(onnx_path, to_input(images, arch.normalisation).numpy())
    truth = [label == 1 for folder in folders for label in load_frame_labels(folder, "binary")]
    logits = [cv2.resize(s[0], (t.shape[1], t.shape[0]), interpolation=cv2.INTER_LINEAR) for s, t in zip(scores, truth)]
    return logits, truth


def score_at(logits, truth, probability):
    cut = math.log(probability / (1 - probability))
    return summarise([logit > cut for logit in logits], truth)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("manifest")
    p.add_argument("--validation", nargs="+", required=True, help="sequence folders the threshold is chosen on")
    p.add_argument("--test", nargs="+", required=True, help="held-out sequence folders, scored at the choice")
    p.add_argument("--json", help="also write the sweep and the choice to this file")
    args = p.parse_args(argv)
    with open(args.manifest) as f:
        manifest = json.load(f)
    if manifest["output"]["kind"] != "logit":
        raise SystemExit(f"{args.manifest}: output kind {manifest['output']['kind']}, a threshold needs one logit")
    onnx_path = os.path.join(os.path.dirname(os.path.abspath(args.manifest)), manifest["onnx"])

    logits, truth = frame_logits(manifest, onnx_path, args.validation)
    sweep = {c: score_at(logits, truth, c) for c in CANDIDATES}
    chosen = max(CANDIDATES, key=lambda c: (sweep[c]["iou"], -abs(c - 0.5)))
    print(f"{'threshold':<10} " + " ".join(f"{s:<24}" for s in SCORES).rstrip() + "   (validation, "
          f"{len(truth)} frames)")
    for c in CANDIDATES:
        mark = " <- chosen" if c == chosen else ""
        print(f"{c:<10.2f} " + " ".join(f"{sweep[c][s]:<24.4f}" for s in SCORES).rstrip() + mark)

    logits, truth = frame_logits(manifest, onnx_path, args.test)
    test = {c: score_at(logits, truth, c) for c in sorted({0.5, chosen})}
    print(f"test ({len(truth)} frames):")
    for c, scores in test.items():
        print(f"{c:<10.2f} " + " ".join(f"{scores[s]:<24.4f}" for s in SCORES).rstrip())
    if args.json:
        strip = lambda scores: {s: scores[s] for s in SCORES}  # noqa: E731
        with open(args.json, "w") as f:
            json.dump({"manifest": args.manifest, "validation": [os.path.basename(v) for v in args.validation],
                       "test": [os.path.basename(t) for t in args.test], "chosen_threshold": chosen,
                       "validation_sweep": {str(c): strip(s) for c, s in sweep.items()},
                       "test_scores": {str(c): strip(s) for c, s in test.items()}}, f, indent=2)
            f.write("\n")


if __name__ == "__main__":
    main(sys.argv[1:])
