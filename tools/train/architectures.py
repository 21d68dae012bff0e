"""The trainable architectures and the conventions they ship with (loss, optimiser, input, output)."""

from dataclasses import dataclass

import torch

from fcn8s import FCN8s
from icnet import ICNet
from losses import bce_minus_log_jaccard, binary_cross_entropy, cascade_cross_entropy
from ternausnet import TernausNet16
from unet import UNet


@dataclass(frozen=True)
class Architecture:
    build: object            # (width, classes[, dropout for FCN8s]) -> nn.Module
    loss: object             # (network output in training mode, target) -> scalar
    optimiser: str           # "adam" or "rmsprop"
    normalisation: str       # see normalisation.py
    output: str              # "logit": 1 channel, sigmoid > 0.5 rejects; "classes": C scores, argmax
    has_vgg16_encoder: bool
    seed: str                # where the architecture and its training recipe come from


ARCHITECTURES = {
    "ternausnet16": Architecture(lambda width, classes: TernausNet16(width), bce_minus_log_jaccard, "adam",
                                 "imagenet", "logit", True, "endoscope seed (Wu et al. 2022), tables 1-2, eq. 5"),
    "unet": Architecture(lambda width, classes: UNet(width), bce_minus_log_jaccard, "adam", "imagenet", "logit",
                         False, "endoscope seed's baseline (Ronneberger et al. U-Net)"),
    "icnet": Architecture(lambda width, classes: ICNet(width, classes), cascade_cross_entropy, "adam", "imagenet",
                          "classes", False, "driving seed (Sheng et al. 2019), ICNet cascade, eq. 1"),
    "fcn8s": Architecture(lambda width, classes, dropout=0.5: FCN8s(width, dropout=dropout),
                          binary_cross_entropy, "rmsprop", "signed", "logit", True,
                          "underwater seed, section 4.4 (FCN8s on VGG16, BCE, RMSProp)"),
}


def make_optimiser(kind, parameters, learning_rate, weight_decay):
    if kind == "adam":
        return torch.optim.Adam(parameters, lr=learning_rate, weight_decay=weight_decay)
    if kind == "rmsprop":
        return torch.optim.RMSprop(parameters, lr=learning_rate, weight_decay=weight_decay, momentum=0.0)
    raise ValueError(f"unknown optimiser '{kind}'")


def predict_labels(scores, output):
    """Per-pixel decision of the network output (eval mode): reject mask for logits, class ids otherwise."""
    if output == "logit":
        return (scores[:, 0] > 0).to(torch.uint8)
    return scores.argmax(dim=1).to(torch.uint8)
