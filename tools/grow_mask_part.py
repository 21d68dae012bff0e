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
    return [line.split() for line in open(f"{folder}/mask.txt") if line.strip() and not line.startswith("#")]


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    dynamic, static, out, radius = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    grow = lambda part: cv2.dilate(part.astype(np.uint8), kernel) > 0
    masks, static_masks = entries(dynamic), entries(static)
    pairs = list(zip(masks, static_masks))
    if len(masks) != len(static_masks):
        sys.exit("grow_mask_part: the two renders have different frame counts")
    shares = []
    for variant in ("moving", "static"):
        target = f"{out}/{variant}{radius}"
        os.makedirs(f"{target}/mask", exist_ok=True)
        for name in ("rgb", "rgb.txt", "groundtruth.txt", "camera.yaml", "depth", "depth.txt"):
            if not os.path.lexists(f"{target}/{name}"):
                os.symlink(os.path.abspath(f"{dynamic}/{name}"), f"{target}/{name}")
        with open(f"{target}/mask.txt", "w") as listing:
            listing.write(f"# masks (255 = not to be trusted), the {variant} part grown by {radius} pixels\n")
            for (stamp, path), (_, static_path) in pairs:
                mask = cv2.imread(f"{dynamic}/{path}", cv2.IMREAD_GRAYSCALE) > 0
                still = cv2.imread(f"{static}/{static_path}", cv2.IMREAD_GRAYSCALE) > 0
                if (still & ~mask).any():
                    sys.exit(f"grow_mask_part: {static_path} masks pixels that {path} does not: not twins")
                moving = mask & ~still
                grown = (grow(moving) | still) if variant == "moving" else (moving | grow(still))
                if variant == "moving":
                    shares.append((moving.mean(), still.mean()))
                cv2.imwrite(f"{target}/{path}", grown.astype(np.uint8) * 255)
                listing.write(f"{stamp} {path}\n")
    moving_share, static_share = np.mean(shares, axis=0)
    print(f"moving objects {100 * moving_share:.1f} % of the image, static mask {100 * static_share:.1f} %")


if __name__ == "__main__":
    main()
