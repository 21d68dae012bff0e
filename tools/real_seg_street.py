"""Writes tests/data/real-seg/street: 10 labelled colour frames of OpenCV's vtest.avi (opencv-doc) and the
frame before each (MotionSegmenter needs a pair). A maintainer tool; the tests read the committed copies.

How the labels are made (tests/data/real-seg/street/README.md says the same):
- people (255): the camera is fixed, so a person is where the frame differs from the clip's background, the
  per-pixel median of every third frame of the whole clip (265 frames, 795 in all). Foreground = largest
  channel difference > 30 grey levels, opened 3x3, closed 5x5, components under 4 px dropped, holes filled.
  Every frame was then checked by eye against its outline overlay (found: no false region to remove, no
  person missing; the people partly hidden by the lamp post's sign are labelled where they are visible).
- parked vehicles (128): the white van and the blue car at the top right never move, so no difference finds
  them: each is a polygon drawn by hand on the median background at 12x zoom (VEHICLES below), the same in
  every frame. People are painted over vehicles (a head shows between them in frame 715).

Usage: /usr/bin/python3 tools/real_seg_street.py VTEST_AVI OUT   (VTEST_AVI from opencv-doc 4.6.0+dfsg-12:
       usr/share/doc/opencv-doc/examples/data/vtest.avi; OUT e.g. tests/data/real-seg/street)
"""
import os
import sys

import cv2
import numpy as np

FRAMES = list(range(40, 795, 75))[:10]  # 40, 115, ..., 715: spread over the clip, people in each
SIZE = (384, 288)  # halved by area averaging, as tests/data/real/opencv-vtest-still
THRESHOLD = 30
VEHICLES = {  # (x, y) at 384x288, clockwise, traced on the median background
    "white van": [(328, 23), (355, 23), (357, 27), (360, 31), (361, 40), (361, 47), (356, 48), (350, 47),
                  (333, 47), (328, 48), (326, 44), (326, 30)],
    "blue car": [(372, 26), (381, 24), (383, 24), (383, 47), (372, 47), (369, 43), (369, 33), (371, 28)],
}
PERSON, VEHICLE = 255, 128


def read_clip(path):
    capture = cv2.VideoCapture(path)
    frames = []
    while True:
        ok, image = capture.read()
        if not ok:
            break
        frames.append(cv2.resize(image, SIZE, interpolation=cv2.INTER_AREA))
    if len(frames) < FRAMES[-1] + 1:
        raise SystemExit(f"{path}: {len(frames)} frames, expected at least {FRAMES[-1] + 1}")
    return frames


def people(frame, background):
    difference = cv2.absdiff(frame, background).max(axis=2)
    mask = np.where(difference > THRESHOLD, 255, 0).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask)
    for k in range(1, count):
        if stats[k, cv2.CC_STAT_AREA] < 4:
            mask[labels == k] = 0
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    filled = np.zeros_like(mask)
    cv2.drawContours(filled, contours, -1, 255, cv2.FILLED)  # holes inside a person (clothes like the road)
    return filled


def main(video, out):
    frames = read_clip(video)
    background = np.median(np.stack(frames[::3]), axis=0).astype(np.uint8)
    for sub in ("images", "previous", "masks"):
        os.makedirs(os.path.join(out, sub), exist_ok=True)
    for index in FRAMES:
        name = f"{index:06d}"
        label = np.zeros(frames[index].shape[:2], np.uint8)
        for polygon in VEHICLES.values():
            cv2.fillPoly(label, [np.array(polygon, np.int32)], VEHICLE)
        label[people(frames[index], background) > 0] = PERSON
        jpeg = [cv2.IMWRITE_JPEG_QUALITY, 92]
        cv2.imwrite(os.path.join(out, "images", name + ".jpg"), frames[index], jpeg)
        cv2.imwrite(os.path.join(out, "previous", f"{index - 1:06d}.jpg"), frames[index - 1], jpeg)
        cv2.imwrite(os.path.join(out, "masks", name + ".png"), label)
        print(name, "people", int((label == PERSON).sum()), "vehicles", int((label == VEHICLE).sum()))


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2])
