#!/usr/bin/python3
"""Copies a dynamic world's dataset with one part of its mask grown, to tell which border a run depends on.

    tools/grow_mask_part.py DYNAMIC STATIC OUT RADIUS

DYNAMIC and STATIC are maskslam-synth renders of the same world, path and look (the second with --static):
the dynamic mask always contains the static twin's (water, snow, text), so their difference is the moving
objects. Writes OUT/movingR, the moving objects' part grown by R pixels (an elliptic dilation) and the static
part as it was, and OUT/staticR, the other way round; images, ground truth and camera.yaml are symlinks.
"""
import os
import sys

import cv2
import numpy as np


def entries(folder):
    if not os.path.isfile(f"{folder}/mask.txt"):
        sys.exit(f"grow_mask_part: {folder} has no mask.txt (a maskslam-synth render?)")
    return [line.split() for line in open(f"{folder}/mask.txt") if line.strip() and not line.startswith("#")]


def read_mask(path):
    image = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if image is None:
        sys.exit(f"grow_mask_part: cannot read {path}")
    return image > 0


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    dynamic, static, out, radius = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    masks, static_masks = entries(dynamic), entries(static)
    if len(masks) != len(static_masks):
        sys.exit("grow_mask_part: the two renders have different frame counts")
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    grow = lambda part: cv2.dilate(part.astype(np.uint8), kernel) > 0
    targets = {variant: f"{out}/{variant}{radius}" for variant in ("moving", "static")}
    listings = {}
    for variant, target in targets.items():
        os.makedirs(f"{target}/mask", exist_ok=True)
        for name in ("rgb", "rgb.txt", "groundtruth.txt", "camera.yaml", "depth", "depth.txt"):
            if not os.path.lexists(f"{target}/{name}"):
                os.symlink(os.path.abspath(f"{dynamic}/{name}"), f"{target}/{name}")
        listings[variant] = open(f"{target}/mask.txt", "w")
        listings[variant].write(f"# masks (255 = not to be trusted), the {variant} part grown by {radius} pixels\n")
    shares = []
    for (stamp, path), (_, static_path) in zip(masks, static_masks):
        mask, still = read_mask(f"{dynamic}/{path}"), read_mask(f"{static}/{static_path}")
        if (still & ~mask).any():
            sys.exit(f"grow_mask_part: {static_path} masks pixels that {path} does not: not twins")
        moving = mask & ~still
        shares.append((moving.mean(), still.mean()))
        for variant, grown in (("moving", grow(moving) | still), ("static", moving | grow(still))):
            cv2.imwrite(f"{targets[variant]}/{path}", grown.astype(np.uint8) * 255)
            listings[variant].write(f"{stamp} {path}\n")
    for listing in listings.values():
        listing.close()
    moving_share, static_share = np.mean(shares, axis=0)
    print(f"moving objects {100 * moving_share:.1f} % of the image, static mask {100 * static_share:.1f} %")


if __name__ == "__main__":
    main()
