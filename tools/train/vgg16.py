"""VGG16 convolutional trunk (13 3x3 convolutions in five blocks) shared by TernausNet-16 and FCN8s."""

import torch
from torch import nn

# (output channels, convolutions) of VGG16's five blocks, each followed by a 2x2 max pooling in the
# classifier; the encoders here return each block's output before that pooling.
VGG16_BLOCKS = ((64, 2), (128, 2), (256, 3), (512, 3), (512, 3))

# Index of every convolution inside torchvision's vgg16().features, in order, so a user's torchvision
# checkpoint ("features.<index>.weight") maps onto the blocks.
TORCHVISION_CONV_INDICES = (0, 2, 5, 7, 10, 12, 14, 17, 19, 21, 24, 26, 28)


def scaled(channels, width):
    """Channel count of a layer that has `channels` at width 1 (at least 4, so tiny widths still work)."""
    return max(4, int(round(channels * width)))


def kaiming_init(module):
    """He initialisation (fan-out, ReLU) of every convolution, as torchvision's VGG: PyTorch's default
    shrinks the signal layer by layer, and these deep plain stacks then barely train from scratch."""
    for layer in module.modules():
        if isinstance(layer, (nn.Conv2d, nn.ConvTranspose2d)):
            nn.init.kaiming_normal_(layer.weight, mode="fan_out", nonlinearity="relu")
            if layer.bias is not None:
                nn.init.zeros_(layer.bias)


def conv_relu(in_channels, out_channels, kernel_size=3, dilation=1):
    padding = dilation * (kernel_size // 2)
    return nn.Sequential(nn.Conv2d(in_channels, out_channels, kernel_size, padding=padding, dilation=dilation),
                         nn.ReLU(inplace=True))


class Vgg16Encoder(nn.Module):
    """Returns the outputs of the five blocks (strides 1, 2, 4, 8, 16); block k+1 starts with a max pool."""

    def __init__(self, width=1.0):
        super().__init__()
        self.pool = nn.MaxPool2d(2, 2)
        self.channels = [scaled(c, width) for c, _ in VGG16_BLOCKS]
        blocks = []
        in_channels = 3
        for out_channels, (_, count) in zip(self.channels, VGG16_BLOCKS):
            layers = []
            for _ in range(count):
                layers.append(conv_relu(in_channels, out_channels))
                in_channels = out_channels
            blocks.append(nn.Sequential(*layers))
        self.blocks = nn.ModuleList(blocks)
        kaiming_init(self)

    def convolutions(self):
        return [layer[0] for block in self.blocks for layer in block]

    def forward(self, x):
        features = []
        for index, block in enumerate(self.blocks):
            x = block(x if index == 0 else self.pool(x))
            features.append(x)
        return features

    def load_torchvision(self, path):
        """Copies the 13 convolutions of a torchvision vgg16 state dict (file at `path`) into this encoder.

        Only width 1 has VGG16's channel counts; any other width, or a file that is not a VGG16 (e.g.
        vgg16_bn, whose convolutions sit at other indices), raises ValueError naming the mismatch."""
        state = torch.load(path, map_location="cpu")
        if isinstance(state, nn.Module):
            state = state.state_dict()
        for conv, index in zip(self.convolutions(), TORCHVISION_CONV_INDICES):
            for name in ("weight", "bias"):
                key = f"features.{index}.{name}"
                if key not in state:
                    raise ValueError(f"{path}: no '{key}' (expected a torchvision vgg16 state dict)")
                target = getattr(conv, name)
                if tuple(state[key].shape) != tuple(target.shape):
                    raise ValueError(f"{path}: '{key}' has shape {tuple(state[key].shape)}, this encoder needs "
                                     f"{tuple(target.shape)} (ImageNet weights fit width 1 only)")
                with torch.no_grad():
                    target.copy_(state[key])
