"""Training-time augmentation on uint8 batches: flips, colour jitter, sensor noise, and (all off by
default) the transfer augmentations of the underwater network: water re-veiling from depth, hue rotation,
colour casts, random scale, blur and JPEG compression."""

import math
from dataclasses import dataclass

import cv2
import numpy as np
import torch


@dataclass
class Transfer:
    """Strengths of the transfer augmentations; the defaults switch every one off (the endoscope and
    driving models, and any run that does not ask, train exactly as before)."""
    water_veil: float = 0.0   # probability: replace the world's water with a random sunlit veil (needs depth)
    open_water: float = 0.0   # of the veiled images, the share whose static scene ends at U[0, 5] m (beyond: water)
    hue: float = 0.0          # degrees: rotate the hue about the grey axis by U[-hue, hue]
    colour_cast: float = 0.0  # per-channel gains exp(U[-c, c]) (white balance, grey-world shifts)
    scale: float = 1.0        # zoom by a factor in [1/scale, scale]: crop in, or shrink with mirrored borders
    crop_zoom: float = 1.0    # crop in only, by a factor U[1, crop_zoom] (windows of open water or of seabed)
    blur: float = 0.0         # probability of a Gaussian blur, sigma U[0.5, 2] pixels
    jpeg: float = 0.0         # probability of a JPEG round trip at quality U[20, 90]

    def describe(self):
        parts = []
        if self.water_veil:
            parts.append(f"water re-veil p {self.water_veil:g}")
        if self.open_water:
            parts.append(f"visibility cut U[0, 5] m on {self.open_water:g} of the veiled")
        if self.hue:
            parts.append(f"hue rotation U[-{self.hue:g}, {self.hue:g}] deg")
        if self.colour_cast:
            parts.append(f"channel gains exp(U[-{self.colour_cast:g}, {self.colour_cast:g}])")
        if self.scale != 1:
            parts.append(f"scale U[1/{self.scale:g}, {self.scale:g}]")
        if self.crop_zoom != 1:
            parts.append(f"crop zoom U[1, {self.crop_zoom:g}]")
        if self.blur:
            parts.append(f"Gaussian blur p {self.blur:g}")
        if self.jpeg:
            parts.append(f"JPEG p {self.jpeg:g}")
        return parts


def _uniform(generator, low, high, shape=()):
    return low + (high - low) * torch.rand(shape, generator=generator)


def water_veil(image, depth, generator, cut=None, static=None):
    """One image (3 x H x W, RGB float) re-lit as sunlit water: I' = k I exp(-(beta_c + b) d) + A(y) (1 - exp(-b d))
    (the underwater world's model, docs/worlds.md, with a backscatter coefficient b of its own) with a random
    veil colour A from deep blue to green, brighter towards the surface (top), random red-fastest
    attenuation beta_c, backscatter b (log-uniform in [0.05, 1.5] per metre) and scene gain k. Pixels without
    depth (open water) become the veil. Returns the image and the pixels the veil hides (under 5 % of the
    scene left), which the caller labels reject. `cut` (metres): also hide the static scene beyond it."""
    _, height, width = image.shape
    hue = float(_uniform(generator, 160, 250))     # degrees: cyan-green .. blue
    saturation = float(_uniform(generator, 0.35, 0.95))
    value = float(_uniform(generator, 0.3, 0.95)) * 255
    hsv = np.uint8([[[hue / 2, saturation * 255, value]]])
    colour = torch.tensor(cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)[0, 0], dtype=torch.float32).view(3, 1, 1)
    gradient = float(_uniform(generator, 0.0, 0.8))
    rows = torch.linspace(0.5, -0.5, height).view(1, height, 1)
    veil = (colour * (1 + gradient * rows)).clamp(0, 255)
    red = _uniform(generator, 0.2, 0.6)  # per metre; green and blue slower, in clear or green water
    beta = torch.stack([red, red * _uniform(generator, 0.1, 0.5), red * _uniform(generator, 0.1, 0.6)]).view(3, 1, 1)
    # Backscatter with one coefficient for all channels (the direct signal and the backscatter attenuate
    # differently in real water): per-channel backscatter would add the veil's red where the direct red
    # is gone, turning the seabed orange under a pale veil.
    scatter = math.exp(float(_uniform(generator, math.log(0.05), math.log(1.5))))
    gain = float(_uniform(generator, 0.9, 2.0))
    d = depth.view(1, height, width)
    direct = torch.where(d > 0, torch.exp(-(beta + scatter) * d), torch.zeros(()))
    through = torch.where(d > 0, torch.exp(-scatter * d), torch.zeros(()))
    # What the veil hides (under 5 % of it left) has no visible structure any more: water, as the world
    # labels seabed beyond its lamp's reach.
    if cut is not None:
        # A visibility wall for the static scene (`static`: its pixels, all when None): nothing of it beyond
        # `cut` metres shows (over a 0.25 m fade), so at 0 the moving things swim in open water.
        beyond = ((d - cut) / 0.25).clamp(0, 1)
        if static is not None:
            beyond = beyond * static.view(1, height, width)
        through = torch.where(d > 0, through * (1 - beyond), through)
        direct = direct * (1 - beyond)
    hidden = (through < 0.05).view(height, width)
    return gain * image * direct + veil * (1 - through), hidden


def _hue_rotation(degrees):
    """3x3 rotation of RGB about the grey axis (1, 1, 1)/sqrt(3) by `degrees`."""
    a = math.radians(degrees)
    c, s, k = math.cos(a), math.sin(a), 1 / 3
    q = math.sqrt(k) * s
    return torch.tensor([[c + (1 - c) * k, (1 - c) * k - q, (1 - c) * k + q],
                         [(1 - c) * k + q, c + (1 - c) * k, (1 - c) * k - q],
                         [(1 - c) * k - q, (1 - c) * k + q, c + (1 - c) * k]], dtype=torch.float32)


def _rescale(image, label, factor, generator):
    """Zoom by `factor` about a random centre: > 1 crops in, < 1 shrinks and mirrors the borders."""
    _, height, width = image.shape
    array = image.permute(1, 2, 0).numpy()
    labels = label.numpy().astype(np.uint8)
    if factor >= 1:
        w, h = max(1, round(width / factor)), max(1, round(height / factor))
        x = int(torch.randint(0, width - w + 1, (), generator=generator))
        y = int(torch.randint(0, height - h + 1, (), generator=generator))
        array = cv2.resize(array[y:y + h, x:x + w], (width, height), interpolation=cv2.INTER_LINEAR)
        labels = cv2.resize(labels[y:y + h, x:x + w], (width, height), interpolation=cv2.INTER_NEAREST)
    else:
        w, h = max(1, round(width * factor)), max(1, round(height * factor))
        x = int(torch.randint(0, width - w + 1, (), generator=generator))
        y = int(torch.randint(0, height - h + 1, (), generator=generator))
        small = cv2.resize(array, (w, h), interpolation=cv2.INTER_AREA)
        small_labels = cv2.resize(labels, (w, h), interpolation=cv2.INTER_NEAREST)
        border = (y, height - h - y, x, width - w - x)
        array = cv2.copyMakeBorder(small, *border, cv2.BORDER_REFLECT_101)
        labels = cv2.copyMakeBorder(small_labels, *border, cv2.BORDER_REFLECT_101)
    return torch.from_numpy(np.ascontiguousarray(array)).permute(2, 0, 1), torch.from_numpy(labels).long()


def _jpeg(image, quality):
    bgr = cv2.cvtColor(image.permute(1, 2, 0).clamp(0, 255).byte().numpy(), cv2.COLOR_RGB2BGR)
    ok, encoded = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, quality])
    decoded = cv2.cvtColor(cv2.imdecode(encoded, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    return torch.from_numpy(decoded).permute(2, 0, 1).float()


def _transfer(images, labels, depths, generator, options):
    for i in range(images.shape[0]):
        if options.water_veil and depths is not None and float(torch.rand((), generator=generator)) < options.water_veil:
            cut = None
            if options.open_water and float(torch.rand((), generator=generator)) < options.open_water:
                cut = float(_uniform(generator, 0.0, 5.0))
            images[i], hidden = water_veil(images[i], depths[i], generator, cut, labels[i] == 0)
            labels[i][hidden] = 1
        if options.hue:
            rotation = _hue_rotation(float(_uniform(generator, -options.hue, options.hue)))
            images[i] = torch.einsum("ij,jhw->ihw", rotation, images[i])
        if options.colour_cast:
            gains = torch.exp(_uniform(generator, -options.colour_cast, options.colour_cast, (3, 1, 1)))
            images[i] = images[i] * gains
        if options.scale != 1:
            factor = math.exp(float(_uniform(generator, -math.log(options.scale), math.log(options.scale))))
            images[i], labels[i] = _rescale(images[i].clamp(0, 255), labels[i], factor, generator)
        if options.crop_zoom != 1:
            factor = float(_uniform(generator, 1.0, options.crop_zoom))
            images[i], labels[i] = _rescale(images[i].clamp(0, 255), labels[i], factor, generator)
        if options.blur and float(torch.rand((), generator=generator)) < options.blur:
            sigma = float(_uniform(generator, 0.5, 2.0))
            array = cv2.GaussianBlur(images[i].permute(1, 2, 0).numpy(), (0, 0), sigma)
            images[i] = torch.from_numpy(array).permute(2, 0, 1)
        if options.jpeg and float(torch.rand((), generator=generator)) < options.jpeg:
            images[i] = _jpeg(images[i], int(torch.randint(20, 91, (), generator=generator)))
    return images.clamp(0, 255), labels


def augment(images, labels, generator, vertical_flip=False, jitter=0.2, noise_sigma=6.0, depths=None,
            transfer=None):
    """images B x 3 x H x W float in [0, 255] (RGB), labels B x H x W, depths B x H x W metres (0 = no
    surface) or None; returns augmented copies.

    Per image: horizontal flip (and vertical when the domain has no up, e.g. endoscopy) with probability
    1/2; the transfer augmentations (`Transfer`, in its field order) when asked; brightness/contrast/
    saturation scaled by factors in [1 - jitter, 1 + jitter]; Gaussian noise of a sigma drawn in
    [0, noise_sigma] grey levels."""
    batch = images.shape[0]
    images = images.clone()
    labels = labels.clone()
    flips = [(3, 2)] + ([(2, 1)] if vertical_flip else [])
    for image_dim, label_dim in flips:
        chosen = torch.rand(batch, generator=generator) < 0.5
        images[chosen] = images[chosen].flip(image_dim)
        labels[chosen] = labels[chosen].flip(label_dim)
        if depths is not None:
            depths = depths.clone()
            depths[chosen] = depths[chosen].flip(label_dim)
    if transfer is not None and transfer.describe():
        images, labels = _transfer(images, labels, depths, generator, transfer)

    def factors():
        return (1 + jitter * (2 * torch.rand(batch, 1, 1, 1, generator=generator) - 1))

    grey = images.mean(dim=1, keepdim=True)
    images = grey + (images - grey) * factors()
    mean = images.mean(dim=(1, 2, 3), keepdim=True)
    images = mean + (images - mean) * factors()
    images = images * factors()
    sigma = noise_sigma * torch.rand(batch, 1, 1, 1, generator=generator)
    images = images + sigma * torch.randn(images.shape, generator=generator)
    return images.clamp(0, 255), labels
