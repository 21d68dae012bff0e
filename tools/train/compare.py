#!/usr/bin/python3
"""Compares two networks scored on the same held-out images (endoscope seed, table 3): mean IoU and Dice
of each, and the two-sided Wilcoxon signed-rank p-value over the per-image IoUs.

  /usr/bin/python3 tools/train/compare.py A.json B.json [--into A.json]
--into writes the comparison into that manifest's "comparison" field.
"""

import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from metrics import wilcoxon_signed_rank  # noqa: E402


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("first")
    p.add_argument("second")
    p.add_argument("--split", default="test")
    p.add_argument("--into")
    args = p.parse_args(argv)
    manifests = []
    for path in (args.first, args.second):
        with open(path) as f:
            manifests.append(json.load(f))
    a, b = (m["evaluation"][args.split] for m in manifests)
    if a["sequences"] != b["sequences"] or len(a["per_image_iou"]) != len(b["per_image_iou"]):
        raise SystemExit("the two manifests were not scored on the same images")
    test = wilcoxon_signed_rank([x - y for x, y in zip(a["per_image_iou"], b["per_image_iou"])])
    comparison = {
        "against": manifests[1]["name"], "architecture": manifests[1]["architecture"],
        "images": len(a["per_image_iou"]),
        "iou": [a["iou"], b["iou"]], "dice": [a["dice"], b["dice"]],
        "wilcoxon_per_image_iou": test,
        "note": "both encoders start from random weights (no ImageNet weights on this machine)",
    }
    print(f"{'network':30s} {'IoU':>7s} {'Dice':>7s}")
    for m, scores in zip(manifests, (a, b)):
        print(f"{m['name']:30s} {scores['iou']:7.4f} {scores['dice']:7.4f}")
    print(f"Wilcoxon signed-rank over {comparison['images']} per-image IoUs: W+ {test['w_plus']:.1f} "
          f"W- {test['w_minus']:.1f} z {test['z']:.3f} p {test['p_value']:.3g} "
          f"({'exact' if test['exact'] else 'normal approximation'}, {test['zeros']} zero differences)")
    if args.into:
        with open(args.into) as f:
            target = json.load(f)
        target["comparison"] = comparison
        with open(args.into, "w") as f:
            json.dump(target, f, indent=2)
            f.write("\n")


if __name__ == "__main__":
    main(sys.argv[1:])
