"""The seeds' training losses."""

import torch
import torch.nn.functional as F


def bce_minus_log_jaccard(logits, target, eps=1e-7):
    """Endoscope seed, eq. 5: L = H - log J, H the binary cross-entropy and J the soft Jaccard index of the
    predicted probabilities over the batch. logits B x 1 x H x W, target B x H x W in {0, 1}."""
    target = target.float().unsqueeze(1)
    bce = F.binary_cross_entropy_with_logits(logits, target)
    probability = torch.sigmoid(logits)
    intersection = (probability * target).sum()
    union = probability.sum() + target.sum() - intersection
    return bce - torch.log((intersection + eps) / (union + eps))


def binary_cross_entropy(logits, target):
    """Underwater seed: binary cross-entropy of the 1-channel logits. target B x H x W in {0, 1}."""
    return F.binary_cross_entropy_with_logits(logits, target.float().unsqueeze(1))


# ICNet's weights of the 1/4 (main), 1/8 and 1/16 branch losses (lambda_3, lambda_2, lambda_1 of its paper).
CASCADE_WEIGHTS = (1.0, 0.4, 0.4)


def cascade_cross_entropy(scores, target, weights=CASCADE_WEIGHTS):
    """Driving seed, eq. 1: sum over branches t of w_t times the mean cross-entropy of the branch scores
    against the label map down-sampled (nearest) to that branch's resolution. scores: tuple of
    B x C x h_t x w_t; target B x H x W class ids."""
    total = 0.0
    for branch, weight in zip(scores, weights):
        small = F.interpolate(target.unsqueeze(1).float(), size=branch.shape[2:], mode="nearest")
        total = total + weight * F.cross_entropy(branch, small.squeeze(1).long())
    return total
