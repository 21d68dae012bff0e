"""FCN8s (underwater seed, section 4.4.2): VGG16 trunk, fc6/fc7 as 1x1 convolutions, class scores of
pool5, pool4 and pool3 fused by element-wise sum after transposed-convolution up-sampling x2, x2, then x8."""

import numpy as np
import torch
from torch import nn

from vgg16 import Vgg16Encoder, kaiming_init, scaled


def bilinear_kernel(channels, size):
    """Per-channel bilinear interpolation weights, FCN's initialisation of its up-sampling layers."""
    factor = (size + 1) // 2
    center = factor - 1 if size % 2 == 1 else factor - 0.5
    ramp = 1 - np.abs(np.arange(size) - center) / factor
    weight = np.zeros((channels, channels, size, size), dtype=np.float32)
    weight[range(channels), range(channels)] = np.outer(ramp, ramp)
    return torch.from_numpy(weight)


def upsampler(channels, factor):
    layer = nn.ConvTranspose2d(channels, channels, 2 * factor, stride=factor, padding=factor // 2, bias=False)
    with torch.no_grad():
        layer.weight.copy_(bilinear_kernel(channels, 2 * factor))
    return layer


class FCN8s(nn.Module):
    """Input 1 x 3 x H x W (H, W multiples of 32), output 1 x classes x H x W scores (1 class: a logit)."""

    multiple = 32

    def __init__(self, width=1.0, classes=1, dropout=0.5):
        super().__init__()
        self.encoder = Vgg16Encoder(width)
        e = self.encoder.channels
        fc = scaled(4096, width)
        self.fc = nn.Sequential(nn.Conv2d(e[4], fc, 1), nn.ReLU(inplace=True), nn.Dropout2d(dropout),
                                nn.Conv2d(fc, fc, 1), nn.ReLU(inplace=True), nn.Dropout2d(dropout))
        kaiming_init(self.fc)
        # FCN starts its score layers at zero, so the first predictions are the bilinear-upsampled nothing.
        self.score_fr = nn.Conv2d(fc, classes, 1)
        self.score_pool4 = nn.Conv2d(e[3], classes, 1)
        self.score_pool3 = nn.Conv2d(e[2], classes, 1)
        for score in (self.score_fr, self.score_pool4, self.score_pool3):
            nn.init.zeros_(score.weight)
            nn.init.zeros_(score.bias)
        self.up2_pool5 = upsampler(classes, 2)
        self.up2_pool4 = upsampler(classes, 2)
        self.up8 = upsampler(classes, 8)

    def forward(self, x):
        _, _, f3, f4, f5 = self.encoder(x)
        pool = self.encoder.pool
        score = self.score_fr(self.fc(pool(f5)))
        score = self.up2_pool5(score) + self.score_pool4(pool(f4))
        score = self.up2_pool4(score) + self.score_pool3(pool(f3))
        return self.up8(score)
