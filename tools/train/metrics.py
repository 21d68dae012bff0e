"""Segmentation metrics (IoU, Dice, pixel accuracy) and the Wilcoxon signed-rank test, with the
conventions of the C++ library (include/maskslam/eval/segmentation_metrics.hpp and wilcoxon.hpp)."""

import math

import numpy as np


def binary_scores(predicted, truth):
    """IoU, Dice and pixel accuracy of one binary mask against its ground truth (both bool arrays).
    When neither mask has a pixel, IoU and Dice are 1 (nothing to find, nothing found)."""
    intersection = np.logical_and(predicted, truth).sum()
    predicted_count = predicted.sum()
    truth_count = truth.sum()
    union = predicted_count + truth_count - intersection
    iou = 1.0 if union == 0 else intersection / union
    dice = 1.0 if predicted_count + truth_count == 0 else 2 * intersection / (predicted_count + truth_count)
    accuracy = (predicted == truth).mean()
    return float(iou), float(dice), float(accuracy)


def summarise(predicted_masks, truth_masks):
    """Per-image binary scores and their means, as the endoscope seed reports them (each image scored,
    then averaged), plus the pooled IoU over all pixels of the set."""
    per_image = [binary_scores(p, t) for p, t in zip(predicted_masks, truth_masks)]
    ious, dices, accuracies = (np.array(v) for v in zip(*per_image))
    intersection = sum(np.logical_and(p, t).sum() for p, t in zip(predicted_masks, truth_masks))
    union = sum(np.logical_or(p, t).sum() for p, t in zip(predicted_masks, truth_masks))
    keep_intersection = sum(np.logical_and(~p, ~t).sum() for p, t in zip(predicted_masks, truth_masks))
    keep_union = sum(np.logical_or(~p, ~t).sum() for p, t in zip(predicted_masks, truth_masks))
    pooled_reject = float(intersection / union) if union else 1.0
    pooled_keep = float(keep_intersection / keep_union) if keep_union else 1.0
    return {
        "images": len(per_image),
        "iou": float(ious.mean()),
        "dice": float(dices.mean()),
        "pixel_accuracy": float(accuracies.mean()),
        "pooled_iou": pooled_reject,
        "mean_iou_reject_and_keep": (pooled_reject + pooled_keep) / 2,
        "per_image_iou": [round(float(v), 6) for v in ious],
    }


def class_ious(predicted, truth, classes):
    """Pooled IoU of every class id over a set of label maps (arrays of ids)."""
    result = []
    for c in range(classes):
        intersection = sum(np.logical_and(p == c, t == c).sum() for p, t in zip(predicted, truth))
        union = sum(np.logical_or(p == c, t == c).sum() for p, t in zip(predicted, truth))
        result.append(float(intersection / union) if union else 1.0)
    return result


EXACT_MAX_N = 25


def _normal_cdf(x):
    return 0.5 * (1 + math.erf(x / math.sqrt(2)))


def wilcoxon_signed_rank(differences):
    """Two-sided Wilcoxon signed-rank test of paired differences: zeros dropped, tied |d| share mean ranks,
    exact permutation p when n <= 25 without ties, else the tie- and continuity-corrected normal
    approximation. Returns dict(w_plus, w_minus, statistic, z, p_value, n, zeros, exact)."""
    d = np.asarray(differences, dtype=float)
    if not np.all(np.isfinite(d)):
        raise ValueError("wilcoxon_signed_rank: the differences must be finite")
    nonzero = d[d != 0]
    n = len(nonzero)
    result = {"n": n, "zeros": int(len(d) - n), "w_plus": 0.0, "w_minus": 0.0, "statistic": 0.0,
              "z": 0.0, "p_value": 1.0, "exact": False}
    if n == 0:
        return result
    magnitudes = np.abs(nonzero)
    order = np.argsort(magnitudes, kind="mergesort")
    ranks = np.empty(n)
    tie_correction = 0.0
    i = 0
    while i < n:
        j = i
        while j + 1 < n and magnitudes[order[j + 1]] == magnitudes[order[i]]:
            j += 1
        ranks[order[i:j + 1]] = (i + j) / 2 + 1
        t = j - i + 1
        tie_correction += (t ** 3 - t) / 48
        i = j + 1
    w_plus = float(ranks[nonzero > 0].sum())
    w_minus = float(ranks[nonzero < 0].sum())
    statistic = min(w_plus, w_minus)
    mu = n * (n + 1) / 4
    sigma = math.sqrt(n * (n + 1) * (2 * n + 1) / 24 - tie_correction)
    correction = 0.0 if statistic == mu else 0.5
    z = (statistic - mu + correction) / sigma if sigma > 0 else 0.0
    result.update(w_plus=w_plus, w_minus=w_minus, statistic=statistic, z=min(z, 0.0))
    if n <= EXACT_MAX_N and tie_correction == 0:
        # Count sign patterns by their positive-rank sum (ranks are 1..n without ties).
        counts = np.zeros(n * (n + 1) // 2 + 1)
        counts[0] = 1
        for rank in range(1, n + 1):
            counts[rank:] = counts[rank:] + counts[:-rank].copy()
        p = 2 * counts[: int(statistic) + 1].sum() / 2 ** n
        result.update(p_value=min(1.0, float(p)), exact=True)
    else:
        result["p_value"] = min(1.0, 2 * (1 - _normal_cdf(abs(result["z"]))))
    return result
