"""Input normalisations of the shipped networks (the OnnxSegmenter applies the same to the RGB image)."""

import torch

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
NORMALISATIONS = ("imagenet", "signed")


def normalise(images, kind):
    """images B x 3 x H x W float RGB in [0, 255] -> network input.
    imagenet: (x / 255 - mean) / std per channel; signed: x / 127.5 - 1, in [-1, 1]."""
    if kind == "imagenet":
        mean = torch.tensor(IMAGENET_MEAN, dtype=images.dtype).view(1, 3, 1, 1)
        std = torch.tensor(IMAGENET_STD, dtype=images.dtype).view(1, 3, 1, 1)
        return (images / 255.0 - mean) / std
    if kind == "signed":
        return images / 127.5 - 1.0
    raise ValueError(f"unknown normalisation '{kind}' (one of {', '.join(NORMALISATIONS)})")


def describe(kind):
    """The normalisation as manifest fields: value = (pixel / 255 - mean) / std per RGB channel."""
    if kind == "imagenet":
        return {"kind": "imagenet", "mean": list(IMAGENET_MEAN), "std": list(IMAGENET_STD)}
    return {"kind": "signed", "mean": [0.5, 0.5, 0.5], "std": [0.5, 0.5, 0.5]}
