#!/usr/bin/python3
"""CI smoke test of the training code: a few optimiser steps of every architecture on tiny synthetic
images (a bright disc to segment on textured noise) must lower its seed loss, and the ONNX export must load
in cv2.dnn and match torch within 1e-4 absolute. Also reads a tiny image/mask folder through the data loader and
checks the Wilcoxon test against a hand-computed value. Runs in well under a minute on 2 cores.

  /usr/bin/python3 tools/train/smoke_test.py
"""

import os
import sys
import tempfile

import cv2
import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from architectures import ARCHITECTURES, make_optimiser  # noqa: E402
from augment import Transfer, _hue_rotation, augment, water_veil  # noqa: E402
from datasets import cross_validation_split, load_sequence  # noqa: E402
from metrics import binary_scores, wilcoxon_signed_rank  # noqa: E402
from normalisation import normalise  # noqa: E402
from onnx_export import export, max_difference  # noqa: E402

SIZE = 64
STEPS = 12
LEARNING_RATES = {"adam": 3e-3, "rmsprop": 1e-3}


def disc_images(count, generator, classes):
    """RGB uint8 images with a bright disc (class 1, or 2 with a dark sky band for 3 classes) on noise."""
    images = generator.integers(40, 120, size=(count, SIZE, SIZE, 3), dtype=np.uint8)
    labels = np.zeros((count, SIZE, SIZE), dtype=np.uint8)
    yy, xx = np.mgrid[:SIZE, :SIZE]
    for i in range(count):
        cy, cx, r = generator.integers(16, 48), generator.integers(16, 48), generator.integers(8, 14)
        disc = (yy - cy) ** 2 + (xx - cx) ** 2 < r ** 2
        if classes > 1:
            images[i, :10] = 5
            labels[i, :10] = 1
        images[i][disc] = (230, 220, 90)
        labels[i][disc] = classes - 1 if classes > 1 else 1
    return images, labels


def check_architecture(name, arch, folder):
    torch.manual_seed(0)
    classes = 3 if arch.output == "classes" else 1
    network = arch.build(0.0625, classes)
    images, labels = disc_images(4, np.random.default_rng(1), classes)
    inputs = normalise(torch.from_numpy(images).permute(0, 3, 1, 2).float(), arch.normalisation)
    target = torch.from_numpy(labels).long()
    optimiser = make_optimiser(arch.optimiser, network.parameters(), LEARNING_RATES[arch.optimiser], 0.0)
    network.train()
    losses = []
    for _ in range(STEPS):
        loss = arch.loss(network(inputs), target)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
        losses.append(float(loss))
    assert np.mean(losses[-3:]) < np.mean(losses[:3]), f"{name}: loss did not fall: {losses}"
    path = os.path.join(folder, name + ".onnx")
    export(network, path, SIZE, SIZE)
    difference, bound_ratio = max_difference(network, path, inputs[:2].numpy())
    assert difference <= 1e-4 and bound_ratio <= 1, f"{name}: cv2.dnn differs from torch by {difference}"
    print(f"ok {name}: loss {losses[0]:.4f} -> {losses[-1]:.4f}, cv2.dnn parity {difference:.2g}", flush=True)


def check_data_loader(folder):
    images, labels = disc_images(3, np.random.default_rng(2), 1)
    for sub in ("images", "masks"):
        os.makedirs(os.path.join(folder, "pairs", sub))
    for i, (image, label) in enumerate(zip(images, labels)):
        cv2.imwrite(os.path.join(folder, "pairs", "images", f"{i:03d}.jpg"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR),
                    [cv2.IMWRITE_JPEG_QUALITY, 100])
        cv2.imwrite(os.path.join(folder, "pairs", "masks", f"{i:03d}.png"), label * 255)
    loaded_images, loaded_labels = load_sequence(os.path.join(folder, "pairs"), (32, 32), "binary")
    assert loaded_images.shape == (3, 32, 32, 3) and loaded_labels.shape == (3, 32, 32)
    expected = cv2.resize(labels[0], (32, 32), interpolation=cv2.INTER_NEAREST)
    assert np.array_equal(loaded_labels[0], expected)
    # The disc is yellow: red and green high, blue low, so RGB order survived the BGR file.
    centre = loaded_images[0][loaded_labels[0] == 1].mean(axis=0)
    assert centre[0] > 180 and centre[2] < 140, centre
    augmented, flipped = augment(torch.zeros(4, 3, 8, 8), torch.arange(64).view(1, 8, 8).repeat(4, 1, 1),
                                 torch.Generator().manual_seed(0), vertical_flip=True)
    assert sorted(flipped[0].flatten().tolist()) == list(range(64)) and augmented.min() >= 0
    training, validation = cross_validation_split([f"s{i}" for i in range(8)], 4, 1)
    assert validation == ["s1", "s5"] and len(training) == 6
    print("ok data loader, augmentation, cross-validation split", flush=True)


def check_transfer_augmentation():
    generator = torch.Generator().manual_seed(3)
    # Rotating the hue by 120 degrees about the grey axis takes red to green and green to blue.
    assert torch.allclose(_hue_rotation(120) @ torch.tensor([1.0, 0.0, 0.0]), torch.tensor([0.0, 1.0, 0.0]), atol=1e-6)
    # Re-veiling: no depth = open water = the veil alone (one colour per row, blue-green: red the lowest); a
    # grey surface keeps its red least (red is attenuated fastest).
    image = torch.full((3, 16, 16), 128.0)
    depth = torch.zeros(16, 16)
    depth[8:] = 2.0
    veiled, hidden = water_veil(image, depth, generator)
    assert bool(hidden[:8].all()) and hidden.shape == depth.shape
    water = veiled[:, :8]
    assert torch.allclose(water, water[:, :, :1].expand_as(water)) and bool((water[0] <= water[2]).all())
    assert bool((veiled[0, 8:] < veiled[2, 8:]).all())
    # Every transfer augmentation at once: the labels move with the pixels (the image encodes its label).
    labels = torch.zeros(8, 32, 32, dtype=torch.long)
    labels[:, 2:12, 3:9] = 1
    labels[:, 20:30, 18:22] = 1
    images = (labels * 200 + 20).float().unsqueeze(1).repeat(1, 3, 1, 1)
    options = Transfer(water_veil=1.0, hue=20, colour_cast=0.2, scale=2.0, crop_zoom=1.5, blur=1.0, jpeg=1.0)
    augmented, moved = augment(images, labels, generator, depths=torch.full((8, 32, 32), 0.5), transfer=options,
                               jitter=0.0, noise_sigma=0.0)
    brightness = augmented.mean(dim=1)
    for i in range(8):
        if len(moved[i].unique()) == 1:  # zoomed into one side of an edge: one flat colour
            assert float(brightness[i].max() - brightness[i].min()) < 40, i
            continue
        bright = brightness[i] > (brightness[i].max() + brightness[i].min()) / 2
        agreement = float((bright == (moved[i] == 1)).float().mean())
        assert agreement > 0.9, (i, agreement)
    assert set(moved.unique().tolist()) <= {0, 1} and augmented.min() >= 0 and augmented.max() <= 255
    print("ok transfer augmentation: hue rotation, water veil, labels follow the pixels", flush=True)


def check_metrics():
    iou, dice, accuracy = binary_scores(np.array([1, 1, 0, 0], bool), np.array([1, 0, 1, 0], bool))
    assert (iou, dice, accuracy) == (1 / 3, 0.5, 0.5)
    # d = 1..8 with 4 negative: W- = 4, and P(W+ <= 4) counts 7 of the 256 sign patterns -> p = 14 / 256.
    result = wilcoxon_signed_rank([1, 2, 3, -4, 5, 6, 7, 8])
    assert result["statistic"] == 4 and result["exact"] and abs(result["p_value"] - 14 / 256) < 1e-12
    print("ok metrics and Wilcoxon signed-rank", flush=True)


def main():
    torch.set_num_threads(2)
    with tempfile.TemporaryDirectory() as folder:
        for name, arch in sorted(ARCHITECTURES.items()):
            check_architecture(name, arch, folder)
        check_data_loader(folder)
    check_transfer_augmentation()
    check_metrics()
    print("smoke test passed")


if __name__ == "__main__":
    main()
