"""Plain U-Net (Ronneberger et al.), the endoscope seed's baseline: double 3x3 convolutions, four 2x2 max
poolings, 2x2 transposed-convolution up-sampling, skip concatenations, no pretrained encoder."""

import torch
from torch import nn

from vgg16 import conv_relu, kaiming_init, scaled


def double_conv(in_channels, out_channels):
    return nn.Sequential(conv_relu(in_channels, out_channels), conv_relu(out_channels, out_channels))


class UNet(nn.Module):
    """Input 1 x 3 x H x W (H, W multiples of 16), output 1 x 1 x H x W logits."""

    multiple = 16

    def __init__(self, width=1.0):
        super().__init__()
        channels = [scaled(c, width) for c in (64, 128, 256, 512, 1024)]
        self.pool = nn.MaxPool2d(2, 2)
        self.down = nn.ModuleList()
        in_channels = 3
        for out_channels in channels:
            self.down.append(double_conv(in_channels, out_channels))
            in_channels = out_channels
        self.up = nn.ModuleList()
        self.merge = nn.ModuleList()
        for skip_channels in reversed(channels[:-1]):
            self.up.append(nn.ConvTranspose2d(in_channels, skip_channels, 2, stride=2))
            self.merge.append(double_conv(2 * skip_channels, skip_channels))
            in_channels = skip_channels
        self.final = nn.Conv2d(in_channels, 1, 1)
        kaiming_init(self)

    def forward(self, x):
        skips = []
        for index, block in enumerate(self.down):
            x = block(x if index == 0 else self.pool(x))
            skips.append(x)
        x = skips.pop()
        for up, merge in zip(self.up, self.merge):
            x = merge(torch.cat([up(x), skips.pop()], 1))
        return self.final(x)
