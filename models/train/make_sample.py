#!/usr/bin/python3
"""Builds the bundled evaluation / pipeline-demo sample models/bundled/sample/.

    /usr/bin/python3 models/train/make_sample.py [--out models/bundled/sample]

12 frames of opencv-doc's vtest.avi (frames 506, 510, ..., 550: never trained on, see
data.HELD_OUT_FRAMES), cropped to x 64..511, y 240..575 (448x336: grass and the paved path), saved as JPEG. In
them two walkers enter the bottom-centre corridor from frame 530 on: `synet run` should go GO -> STOP.

Ground truth (masks/, 1 traversable, 0 not, 255 ignore; docs/evaluation.md):
  - static scene: hand-drawn polygons on the median background (sign and its pole, the
    tripod legs, a rock, two yellow bags, traffic cones = 0; a gravel bed at the top edge
    and two flat plates in the grass = 255; grass and pavement = 1);
  - people: the pixels that differ from the median background (background subtraction) = 0;
  - a 3-4 px ignore ring around every non-traversable region (label edges are uncertain);
  - a synthetic negative: the held-out cutout models/bundled/obstacles/crate.png pasted on
    the grass left of the corridor in the first five frames, alpha-blended, marked 0 in
    masks/ and 255 in objects/ (the object-centric FPR's obstacle masks).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from PIL import Image

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import data  # noqa: E402

FRAMES = list(range(506, 551, 4))
# x0, y0, w, h in the 768x576 frame: the corridor (centre 40 % of the columns, bottom 40 %
# of the rows) then holds grass and one small bag, with the other bag, the sign pole and
# the tripod beside it.
CROP = (64, 240, 448, 336)
# Static polygons (x, y) drawn on the median background, in the coordinates of the frame's
# region x 0..511, y 192..575 (shifted by CROP's x0 when drawn).
BLOCKED = {
    "sign": [(412, 10), (445, 10), (445, 52), (412, 52)],
    "sign pole": [(426, 50), (438, 50), (438, 200), (426, 200)],
    "rock": [(160, 80), (165, 66), (175, 58), (188, 62), (193, 78), (175, 84)],
    "bag 1": [(68, 328), (95, 318), (112, 307), (150, 306), (160, 316), (150, 322), (118, 330), (100, 336),
              (75, 336)],
    "bag 2": [(325, 268), (333, 259), (345, 260), (353, 272), (340, 277), (328, 274)],
    "cone 1": [(163, 0), (180, 0), (180, 14), (163, 14)],
    "cone 2": [(290, 0), (308, 0), (308, 17), (290, 17)],
    "cone 3": [(438, 0), (456, 0), (456, 8), (438, 8)],
    "tripod head": [(499, 143), (512, 143), (512, 160), (499, 160)],
}
TRIPOD_LEGS = [((506, 150), (506, 190)), ((505, 190), (460, 279)), ((506, 190), (510, 260))]
IGNORE = {
    "gravel bed": [(185, 0), (340, 0), (340, 22), (185, 22)],
    "plate 1": [(50, 98), (80, 98), (80, 110), (50, 110)],
    "plate 2": [(10, 122), (50, 122), (50, 138), (10, 138)],
}
DRAWN_X0, DRAWN_Y0 = 0, 192  # the region origin the polygons above were drawn in
CRATE = {"frames": FRAMES[:5], "x_center": 60, "y_bottom": 214, "height": 46}  # crop coordinates


def static_labels() -> np.ndarray:
    import cv2
    w, h = CROP[2], CROP[3]
    lab = np.ones((h, w), np.uint8)
    blocked = np.zeros((h, w), np.uint8)
    dx, dy = DRAWN_X0 - CROP[0], DRAWN_Y0 - CROP[1]
    shift = lambda poly: np.array([(x + dx, y + dy) for x, y in poly], np.int32)  # noqa: E731
    for poly in BLOCKED.values():
        cv2.fillPoly(blocked, [shift(poly)], 1)
    for a, b in TRIPOD_LEGS:
        cv2.line(blocked, (a[0] + dx, a[1] + dy), (b[0] + dx, b[1] + dy), 1, thickness=4)
    lab[blocked > 0] = 0
    for poly in IGNORE.values():
        cv2.fillPoly(lab, [shift(poly)], 255)
    return lab


def with_ring(lab: np.ndarray, blocked: np.ndarray, px: int) -> np.ndarray:
    """Marks `blocked` as 0 and a ring of `px` pixels around it as ignore."""
    import cv2
    ring = cv2.dilate(blocked.astype(np.uint8), np.ones((2 * px + 1, 2 * px + 1), np.uint8)) > 0
    out = lab.copy()
    out[ring & (lab == 1)] = 255
    out[blocked > 0] = 0
    return out


def main() -> int:
    import cv2
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", type=Path, default=HERE.parent / "bundled" / "sample")
    args = ap.parse_args()
    for sub in ("images", "masks", "objects"):
        (args.out / sub).mkdir(parents=True, exist_ok=True)
    x0, y0, w, h = CROP
    frames = data.read_vtest(FRAMES)
    bg = data.vtest_background()
    base = static_labels()
    static_blocked = base == 0
    crate = data.load_rgba(data.REPO / "models/bundled/obstacles/crate.png")
    for i, f in enumerate(FRAMES):
        img = frames[f][y0:y0 + h, x0:x0 + w].copy()
        people = data.moving_mask(frames[f], bg)[y0:y0 + h, x0:x0 + w] > 0
        people = cv2.dilate(people.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        lab = with_ring(base, static_blocked | people, 3)
        name = f"vtest_{f:04d}"
        obj = np.zeros((h, w), bool)
        if f in CRATE["frames"]:
            data.paste(img, obj, crate, CRATE["x_center"], CRATE["y_bottom"], CRATE["height"])
            lab = with_ring(lab, obj | (lab == 0), 2)
            Image.fromarray((obj * 255).astype(np.uint8)).save(args.out / "objects" / f"{name}.png")
        Image.fromarray(img).save(args.out / "images" / f"{name}.jpg", quality=90)
        Image.fromarray(lab).save(args.out / "masks" / f"{name}.png")
        cols = slice(int(0.3 * w), int(0.7 * w))
        corridor_people = int(people[int(0.6 * h):, cols].sum())
        print(f"{name}: traversable {np.mean(lab == 1):.2f}, not {np.mean(lab == 0):.3f}, "
              f"ignore {np.mean(lab == 255):.3f}, people px in corridor {corridor_people}, "
              f"crate px {int(obj.sum())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
