"""Training-time augmentation on uint8 batches: flips, colour jitter, sensor noise."""

import torch


def augment(images, labels, generator, vertical_flip=False, jitter=0.2, noise_sigma=6.0):
    """images B x 3 x H x W float in [0, 255] (RGB), labels B x H x W; returns augmented copies.

    Per image: horizontal flip (and vertical when the domain has no up, e.g. endoscopy) with probability
    1/2, brightness/contrast/saturation scaled by factors in [1 - jitter, 1 + jitter], Gaussian noise of a
    sigma drawn in [0, noise_sigma] grey levels."""
    batch = images.shape[0]
    images = images.clone()
    labels = labels.clone()
    flips = [(3, 2)] + ([(2, 1)] if vertical_flip else [])
    for image_dim, label_dim in flips:
        chosen = torch.rand(batch, generator=generator) < 0.5
        images[chosen] = images[chosen].flip(image_dim)
        labels[chosen] = labels[chosen].flip(label_dim)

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
