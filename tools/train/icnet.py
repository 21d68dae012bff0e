"""ICNet (driving seed, section 2): cascade image input at 1/4, 1/2 and full resolution, cascade feature
fusion (CFF: x2 up-sampling, dilated 3x3 convolution + BN on the coarse input, 1x1 convolution + BN on the
fine input, sum), cascade label guidance (auxiliary class scores at 1/16 and 1/8, the main ones at 1/4).

The seed's top branch is PSPNet50; the small variant keeps the structure with a light VGG-style trunk:
- shared trunk (the 1/4 and 1/2 images go through the same weights): three stride-2 stages, /8;
- top branch (1/4 image, reaches 1/32): dilated convolutions and a pyramid pooling module that sums the
  pooled context back onto the features, as ICNet does;
- middle branch: the trunk's 1/16 features of the 1/2 image;
- bottom branch (full image): three light stride-2 convolutions, /8.
"""

import torch
import torch.nn.functional as F
from torch import nn

from vgg16 import scaled


def conv_bn_relu(in_channels, out_channels, stride=1, dilation=1):
    return nn.Sequential(
        nn.Conv2d(in_channels, out_channels, 3, stride=stride, padding=dilation, dilation=dilation, bias=False),
        nn.BatchNorm2d(out_channels), nn.ReLU(inplace=True))


def upsample(x, factor):
    # By scale factor, not by size: OpenCV 4.6 imports Resize only in that form.
    return F.interpolate(x, scale_factor=factor, mode="bilinear", align_corners=False)


class PyramidPooling(nn.Module):
    """Average pools at bins x bins cells (the feature size must divide into them), up-sampled and summed."""

    def __init__(self, bins=(1, 2)):
        super().__init__()
        self.bins = bins

    def forward(self, x):
        # Plain ints: the exported graph must hold these sizes as constants (no Shape ops).
        height, width = int(x.shape[2]), int(x.shape[3])
        out = x
        for b in self.bins:
            if height % b or width % b:
                raise ValueError(f"pyramid pooling: a {height}x{width} feature map does not split into {b}x{b} bins")
            kernel = (height // b, width // b)
            pooled = F.avg_pool2d(x, kernel, stride=kernel)
            out = out + F.interpolate(pooled, scale_factor=(float(kernel[0]), float(kernel[1])), mode="nearest")
        return out


class CascadeFeatureFusion(nn.Module):
    """Fuses coarse F1 (C1 channels) into fine F2 (C2, twice F1's resolution); also returns the class scores
    of the up-sampled F1, the label guidance at F2's resolution."""

    def __init__(self, coarse_channels, fine_channels, out_channels, classes):
        super().__init__()
        self.coarse = nn.Sequential(nn.Conv2d(coarse_channels, out_channels, 3, padding=2, dilation=2, bias=False),
                                    nn.BatchNorm2d(out_channels))
        self.fine = nn.Sequential(nn.Conv2d(fine_channels, out_channels, 1, bias=False), nn.BatchNorm2d(out_channels))
        self.guidance = nn.Conv2d(coarse_channels, classes, 1)

    def forward(self, coarse, fine):
        up = upsample(coarse, 2)
        return F.relu(self.coarse(up) + self.fine(fine)), self.guidance(up)


class ICNet(nn.Module):
    """Input 1 x 3 x H x W (H, W multiples of 32, and of 64 for the 2x2 pyramid bins), output
    1 x classes x H x W scores. In training mode forward returns the scores at 1/4, 1/8 and 1/16."""

    multiple = 64

    def __init__(self, width=1.0, classes=3):
        super().__init__()
        c = lambda n: scaled(n, width)  # noqa: E731
        self.trunk = nn.Sequential(conv_bn_relu(3, c(32), stride=2), conv_bn_relu(c(32), c(32)),
                                   conv_bn_relu(c(32), c(64), stride=2), conv_bn_relu(c(64), c(128), stride=2))
        self.top = nn.Sequential(conv_bn_relu(c(128), c(256)), conv_bn_relu(c(256), c(256), dilation=2),
                                 conv_bn_relu(c(256), c(256), dilation=4), PyramidPooling(),
                                 nn.Conv2d(c(256), c(256), 1, bias=False), nn.BatchNorm2d(c(256)),
                                 nn.ReLU(inplace=True))
        self.bottom = nn.Sequential(conv_bn_relu(3, c(32), stride=2), conv_bn_relu(c(32), c(32), stride=2),
                                    conv_bn_relu(c(32), c(64), stride=2))
        self.cff_top_middle = CascadeFeatureFusion(c(256), c(128), c(128), classes)
        self.cff_middle_bottom = CascadeFeatureFusion(c(128), c(64), c(128), classes)
        self.classifier = nn.Conv2d(c(128), classes, 1)

    def forward(self, x):
        half = F.avg_pool2d(x, 2)
        quarter = F.avg_pool2d(half, 2)
        top = self.top(self.trunk(quarter))
        middle = self.trunk(half)
        fused, guidance16 = self.cff_top_middle(top, middle)
        fused, guidance8 = self.cff_middle_bottom(fused, self.bottom(x))
        scores4 = self.classifier(upsample(fused, 2))
        if self.training:
            return scores4, guidance8, guidance16
        return upsample(scores4, 4)
