"""Image/label sequences for training and evaluation.

A sequence is a folder. Two layouts are read:
- maskslam-synth output (TUM layout): rgb/, mask/ (255 = not to be trusted), depth/ (16-bit, metres x 5000);
- any folder of image/mask pairs: images/ (or image/) and masks/ (or mask/, labels/), a mask sharing its
  image's file stem; non-zero = reject for binary labels, class ids for class labels.
Every image is resized to the network's input size when loaded (area interpolation when shrinking),
labels with nearest neighbour, so the networks see what the C++ OnnxSegmenter feeds them.
"""

import os

import cv2
import numpy as np

IMAGE_DIRS = ("rgb", "images", "image")
MASK_DIRS = ("mask", "masks", "labels")
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")

# Label schemes: how a sequence's files become the per-pixel training target.
#   binary          0 = keep, 1 = reject (mask != 0)
#   driving_classes 0 = static scene with depth, 1 = far or sky (no depth, mask 0), 2 = moving object
#                   (car or pedestrian, mask 255); needs the depth/ folder of maskslam-synth
DRIVING_CLASSES = ("static", "far_or_sky", "moving_object")
LABEL_SCHEMES = ("binary", "driving_classes")
DEPTH_SCALE = 5000.0  # maskslam-synth's 16-bit depth PNG: metres x 5000


def _find_dir(root, candidates, what):
    for name in candidates:
        path = os.path.join(root, name)
        if os.path.isdir(path):
            return path
    raise FileNotFoundError(f"{root}: no {what} folder (looked for {', '.join(candidates)})")


def _read(path, flags):
    image = cv2.imread(path, flags)
    if image is None:
        raise ValueError(f"cannot read image {path}")
    return image


def _resize(image, size, interpolation):
    width, height = size
    if image.shape[1] == width and image.shape[0] == height:
        return image
    if interpolation == cv2.INTER_AREA and (image.shape[1] < width or image.shape[0] < height):
        interpolation = cv2.INTER_LINEAR
    return cv2.resize(image, (width, height), interpolation=interpolation)


def label_from_files(mask, depth, scheme):
    """Training target (uint8) of one frame from its mask and (for driving_classes) its depth image."""
    if scheme == "binary":
        return (mask != 0).astype(np.uint8)
    if scheme == "driving_classes":
        if depth is None:
            raise ValueError("the driving_classes labels need maskslam-synth's depth/ folder")
        label = np.where(depth > 0, 0, 1).astype(np.uint8)
        label[mask != 0] = 2
        return label
    raise ValueError(f"unknown label scheme '{scheme}' (one of {', '.join(LABEL_SCHEMES)})")


def list_pairs(root):
    """(image path, mask path, depth path or None) of every frame of the sequence folder `root`."""
    image_dir = _find_dir(root, IMAGE_DIRS, "image")
    mask_dir = _find_dir(root, MASK_DIRS, "mask")
    depth_dir = os.path.join(root, "depth")
    masks = {os.path.splitext(name)[0]: name for name in os.listdir(mask_dir)}
    pairs = []
    for name in sorted(os.listdir(image_dir)):
        stem, extension = os.path.splitext(name)
        if extension.lower() not in IMAGE_EXTENSIONS:
            continue
        if stem not in masks:
            raise FileNotFoundError(f"{root}: image {name} has no mask in {mask_dir}")
        depth = os.path.join(depth_dir, stem + ".png")
        pairs.append((os.path.join(image_dir, name), os.path.join(mask_dir, masks[stem]),
                      depth if os.path.isfile(depth) else None))
    if not pairs:
        raise FileNotFoundError(f"{root}: no images in {image_dir}")
    return pairs


def _read_label(mask_path, depth_path, scheme, size=None):
    mask = _read(mask_path, cv2.IMREAD_GRAYSCALE)
    depth = None
    if scheme == "driving_classes" and depth_path is not None:
        depth = _read(depth_path, cv2.IMREAD_UNCHANGED)
    if size is not None:
        mask = _resize(mask, size, cv2.INTER_NEAREST)
        depth = None if depth is None else _resize(depth, size, cv2.INTER_NEAREST)
    return label_from_files(mask, depth, scheme)


def load_sequence(root, size, scheme, every=1):
    """Every `every`-th frame of a sequence as (images N x H x W x 3 uint8 RGB, labels N x H x W uint8)."""
    images, labels = [], []
    for image_path, mask_path, depth_path in list_pairs(root)[::every]:
        bgr = _resize(_read(image_path, cv2.IMREAD_COLOR), size, cv2.INTER_AREA)
        images.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
        labels.append(_read_label(mask_path, depth_path, scheme, size))
    return np.stack(images), np.stack(labels)


def load_depths(root, size, every=1):
    """Every `every`-th frame's depth in metres (float32 N x H x W at `size`, nearest; 0 = no surface), or
    None when the sequence has no depth/ folder (a user's image/mask folder)."""
    pairs = list_pairs(root)[::every]
    if any(depth_path is None for _, _, depth_path in pairs):
        return None
    return np.stack([_resize(_read(depth_path, cv2.IMREAD_UNCHANGED), size, cv2.INTER_NEAREST).astype(np.float32)
                     / DEPTH_SCALE for _, _, depth_path in pairs])


def load_frame_labels(root, scheme):
    """The labels of every frame at the frame's own resolution (what a user's mask is scored against)."""
    return [_read_label(mask_path, depth_path, scheme) for _, mask_path, depth_path in list_pairs(root)]


def cross_validation_split(sequences, folds, fold):
    """(training, validation) sequence lists of fold `fold` of `folds`, split by sequence as the endoscope
    seed does (frames of one video are correlated): sequence i validates in fold i mod folds."""
    if not 0 <= fold < folds:
        raise ValueError(f"fold {fold} is not in [0, {folds})")
    if len(sequences) < folds:
        raise ValueError(f"{folds}-fold cross-validation needs at least {folds} sequences, got {len(sequences)}")
    ordered = sorted(sequences)
    validation = [s for i, s in enumerate(ordered) if i % folds == fold]
    training = [s for i, s in enumerate(ordered) if i % folds != fold]
    return training, validation
