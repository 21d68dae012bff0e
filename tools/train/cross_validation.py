#!/usr/bin/python3
"""Summarises a k-fold cross-validation: the validation scores of one manifest per fold, and their mean and
sample standard deviation (the endoscope seed reports its 4-fold results that way).

  /usr/bin/python3 tools/train/cross_validation.py FOLD0.json FOLD1.json FOLD2.json FOLD3.json [--json OUT]
"""

import argparse
import json
import statistics
import sys

SCORES = ("iou", "dice", "pixel_accuracy")


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("manifests", nargs="+")
    p.add_argument("--json", help="also write the per-fold scores and their mean and std to this file")
    args = p.parse_args(argv)
    folds = []
    for path in args.manifests:
        with open(path) as f:
            manifest = json.load(f)
        validation = manifest["evaluation"].get("validation")
        if validation is None:
            raise SystemExit(f"{path}: no validation scores (trained with --fold -1?)")
        folds.append({"manifest": path, "validation_sequences": validation["sequences"],
                      "images": validation["images"], **{s: validation[s] for s in SCORES}})
    summary = {}
    if len(folds) > 1:
        for s in SCORES:
            values = [fold[s] for fold in folds]
            summary[s] = {"mean": statistics.mean(values), "std": statistics.stdev(values)}
    # Columns fit their widest entry: the underwater folds validate on six sequences, and a mean ± std
    # cell is wider than a fold's score.
    names = [" ".join(fold["validation_sequences"]) for fold in folds]
    sequences_width = max(len("validation sequences"), *(len(n) for n in names))
    score_width = len("0.0000 ± 0.0000") if summary else len("pixel accuracy")
    headers = {"iou": "IoU", "dice": "Dice", "pixel_accuracy": "pixel accuracy"}
    print(f"{'fold':<5} {'validation sequences':<{sequences_width}}  {'images':<6}  "
          + "  ".join(f"{headers[s]:<{score_width}}" for s in SCORES).rstrip())
    for i, (fold, sequences) in enumerate(zip(folds, names)):
        print(f"{i:<5} {sequences:<{sequences_width}}  {fold['images']:<6}  "
              + "  ".join(f"{fold[s]:<{score_width}.4f}" for s in SCORES).rstrip())
    if summary:
        label = f"mean ± std ({len(folds)} folds)"
        print(f"{label:<{5 + 1 + sequences_width + 2 + 6}}  "
              + "  ".join(f"{summary[s]['mean']:.4f} ± {summary[s]['std']:.4f}" for s in SCORES))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"folds": folds, "mean_and_sample_std": summary}, f, indent=2)
            f.write("\n")


if __name__ == "__main__":
    main(sys.argv[1:])
