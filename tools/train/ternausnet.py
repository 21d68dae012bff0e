"""TernausNet-16 (endoscope seed, tables 1-2): VGG16 encoder, decoder blocks of a 3x3 convolution and a
4x4 stride-2 transposed convolution, skip concatenations, one logit channel (1 = instrument)."""

import torch
from torch import nn

from vgg16 import Vgg16Encoder, conv_relu, kaiming_init, scaled


class DecoderBlock(nn.Sequential):
    def __init__(self, in_channels, middle_channels, out_channels):
        super().__init__(conv_relu(in_channels, middle_channels),
                         nn.ConvTranspose2d(middle_channels, out_channels, 4, stride=2, padding=1),
                         nn.ReLU(inplace=True))


class TernausNet16(nn.Module):
    """Input 1 x 3 x H x W (H, W multiples of 32), output 1 x 1 x H x W logits."""

    multiple = 32

    def __init__(self, width=1.0):
        super().__init__()
        self.encoder = Vgg16Encoder(width)
        e = self.encoder.channels
        c = lambda n: scaled(n, width)  # noqa: E731 - the decoder table's channel counts at this width
        self.center = DecoderBlock(e[4], c(512), c(256))
        self.dec5 = DecoderBlock(e[4] + c(256), c(512), c(256))
        self.dec4 = DecoderBlock(e[3] + c(256), c(512), c(256))
        self.dec3 = DecoderBlock(e[2] + c(256), c(256), c(64))
        self.dec2 = DecoderBlock(e[1] + c(64), c(128), c(32))
        self.dec1 = conv_relu(e[0] + c(32), c(64))
        self.final = nn.Conv2d(c(64), 1, 1)
        kaiming_init(self)

    def forward(self, x):
        f1, f2, f3, f4, f5 = self.encoder(x)
        d = self.center(self.encoder.pool(f5))
        d = self.dec5(torch.cat([d, f5], 1))
        d = self.dec4(torch.cat([d, f4], 1))
        d = self.dec3(torch.cat([d, f3], 1))
        d = self.dec2(torch.cat([d, f2], 1))
        d = self.dec1(torch.cat([d, f1], 1))
        return self.final(d)
