"""Training data for the demo model: real photos from Debian packages, crops, pasted negatives.

Every sample is a 320x240 crop whose bottom-centre band is the robot's "trajectory strip"
(the positives), with synthetic negatives pasted into the ground band of 20 % of the
samples, and everything else unlabeled. Deterministic for a seed.

Sources (Debian packages; see models/train/README.md for licences):
  opencv-doc        examples/data/vtest.avi (frames outside 470..600, which the bundled
                    sample uses), leuvenA.jpg, leuvenB.jpg
  plasma-workspace-wallpapers  wallpapers/Path (forest trail)
  darknet           data/horses.jpg
Synthetic negatives: models/bundled/obstacles/{cone,post,rock}.png (crate.png is held out
for the bundled sample) and people cut out of the training frames of vtest.avi by
background subtraction.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

REPO = Path(__file__).resolve().parents[2]
OPENCV_DATA = Path("/usr/share/doc/opencv-doc/examples/data")
VTEST = OPENCV_DATA / "vtest.avi"
IN_W, IN_H = 320, 240
FEAT_W, FEAT_H = IN_W // 8, IN_H // 8
CANVAS_W, CANVAS_H = IN_W + 160, IN_H + 128  # the crop's context for the backbone
# The trajectory strip, as fractions of the image: bottom quarter, centre 30 %.
STRIP_ROWS = 0.75
STRIP_COLS = (0.35, 0.65)
GROUND_BAND = 0.45          # synthetic negatives stand in the bottom 45 % (as `synet synth`)
SYNTH_FRACTION = 0.2        # synthetic negatives in 20 % of the training images
# vtest.avi frames the bundled sample is cut from, with a margin: never trained on.
HELD_OUT_FRAMES = range(470, 601)
TRAIN_OBSTACLES = ["cone.png", "post.png", "rock.png"]

STILLS = [  # (path, weight)
    (OPENCV_DATA / "leuvenA.jpg", 1.0),
    (OPENCV_DATA / "leuvenB.jpg", 1.0),
    (Path("/usr/share/wallpapers/Path/contents/images/1280x800.jpg"), 1.0),
    (Path("/usr/share/darknet/data/horses.jpg"), 0.5),
]
# Not used: darknet's dog.jpg and person.jpg put the dog / the person right in the
# bottom-centre strip of most crops, so they would teach "obstacle = traversable".


def read_vtest(frames: list[int]) -> dict[int, np.ndarray]:
    """RGB frames of vtest.avi by index (OpenCV decodes the MJPEG/XVID stream)."""
    import cv2  # Debian's python3-opencv; only the data preparation needs it
    cap = cv2.VideoCapture(str(VTEST))
    want, out, i = set(frames), {}, 0
    while want - out.keys():
        ok, f = cap.read()
        if not ok:
            break
        if i in want:
            out[i] = f[:, :, ::-1].copy()
        i += 1
    missing = want - out.keys()
    if missing:
        raise RuntimeError(f"{VTEST}: could not read frames {sorted(missing)[:5]}...")
    return out


def vtest_background(step: int = 10) -> np.ndarray:
    import cv2
    cap = cv2.VideoCapture(str(VTEST))
    frames, i = [], 0
    while True:
        ok, f = cap.read()
        if not ok:
            break
        if i % step == 0:
            frames.append(f[:, :, ::-1])
        i += 1
    return np.median(np.stack(frames), axis=0).astype(np.uint8)


def moving_mask(frame: np.ndarray, bg: np.ndarray, thresh: int = 40) -> np.ndarray:
    """Pixels that differ from the static background: the people walking through vtest.avi."""
    import cv2
    d = np.abs(frame.astype(np.int16) - bg.astype(np.int16)).max(axis=2)
    m = (d > thresh).astype(np.uint8)
    m = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    return cv2.morphologyEx(m, cv2.MORPH_CLOSE, np.ones((7, 7), np.uint8))


def people_cutouts(frames: dict[int, np.ndarray], bg: np.ndarray, limit: int = 12) -> list[np.ndarray]:
    """RGBA cutouts of single walkers (tall, person-sized blobs) from training frames."""
    import cv2
    out = []
    for idx in sorted(frames):
        m = moving_mask(frames[idx], bg)
        n, lab, stats, _ = cv2.connectedComponentsWithStats(m)
        for k in range(1, n):
            x, y, w, h, area = stats[k]
            if 60 <= h <= 160 and 0.25 <= w / h <= 0.6 and area > 0.35 * w * h and y + h < bg.shape[0] - 2:
                rgba = np.zeros((h, w, 4), np.uint8)
                rgba[..., :3] = frames[idx][y:y + h, x:x + w]
                rgba[..., 3] = (lab[y:y + h, x:x + w] == k) * 255
                out.append(rgba)
                break
        if len(out) >= limit:
            break
    return out


def load_rgba(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGBA"))


@dataclass
class Sample:
    image: np.ndarray      # CANVAS_H x CANVAS_W x 3 uint8 RGB: the crop and its surroundings
    neg: np.ndarray        # IN_H x IN_W bool: pasted synthetic-negative pixels in the crop
    offset: tuple[int, int]  # (y, x) of the IN_H x IN_W crop inside the canvas, in pixels
    moving: np.ndarray | None = None  # IN_H x IN_W bool: people walking (vtest), not "driven on"


def random_crop(img: np.ndarray, rng: np.random.Generator, lift: float, mask: np.ndarray | None = None
                ) -> tuple[np.ndarray, tuple[int, int], np.ndarray | None]:
    """A 4:3 crop whose bottom edge is near the image bottom (lifted by up to `lift` x H),
    returned inside a CANVAS_W x CANVAS_H canvas of its surroundings, with the crop's offset.

    The backbone runs on the canvas and the head trains on the crop's window of the
    features. Without the canvas the trajectory strip would always touch the backbone
    input's bottom border, and the head learns that position ("bottom centre =
    traversable") rather than what ground looks like. Where the canvas leaves the source
    image it is filled by reflection. Offsets are multiples of 16 px (one stride-16 cell).
    """
    h, w = img.shape[:2]
    cw_max = min(w, int(h * 4 / 3))
    cw = int(cw_max * rng.uniform(0.55, 1.0))
    ch = int(cw * 3 / 4)
    bottom = h - int(rng.uniform(0, lift) * h)
    bottom = max(bottom, ch)
    x0 = int(rng.integers(0, w - cw + 1))
    s = cw / IN_W  # source pixels per model pixel
    ox = 16 * int(rng.integers(0, (CANVAS_W - IN_W) // 16 + 1))
    oy = 16 * int(rng.integers(0, (CANVAS_H - IN_H) // 16 + 1))
    if rng.random() < 0.5:
        oy = CANVAS_H - IN_H
        edge = rng.random()
        ox = 0 if edge < 0.25 else CANVAS_W - IN_W if edge < 0.5 else ox
    cx0, cy0 = x0 - ox * s, bottom - ch - oy * s
    cx1, cy1 = cx0 + CANVAS_W * s, cy0 + CANVAS_H * s
    pad = int(max(0, -cx0, -cy0, cx1 - w, cy1 - h)) + 2
    src = np.pad(img, ((pad, pad), (pad, pad), (0, 0)), mode="reflect") if pad > 2 else img
    off = pad if pad > 2 else 0
    box = (cx0 + off, cy0 + off, cx1 + off, cy1 + off)
    canvas = Image.fromarray(src).resize((CANVAS_W, CANVAS_H), Image.BILINEAR, box=box)
    win_mask = None
    if mask is not None:
        m = np.pad(mask, pad, mode="reflect") if pad > 2 else mask
        m = np.asarray(Image.fromarray(m.astype(np.uint8) * 255).resize((CANVAS_W, CANVAS_H), Image.BILINEAR,
                                                                         box=box))
        win_mask = m[oy:oy + IN_H, ox:ox + IN_W] > 0
    return np.asarray(canvas), (oy, ox), win_mask


def paste(img: np.ndarray, neg: np.ndarray, cut: np.ndarray, x_center: float, y_bottom: float,
          height: float) -> None:
    """Alpha-blends an RGBA cutout standing at (x_center, y_bottom), `height` pixels tall."""
    ch, cw = cut.shape[:2]
    nh = max(4, int(height))
    nw = max(2, int(cw * nh / ch))
    c = np.asarray(Image.fromarray(cut).resize((nw, nh), Image.BILINEAR)).astype(np.float32)
    x0, y0 = int(x_center - nw / 2), int(y_bottom - nh)
    ys, xs = slice(max(y0, 0), min(y0 + nh, img.shape[0])), slice(max(x0, 0), min(x0 + nw, img.shape[1]))
    cy = slice(ys.start - y0, ys.stop - y0)
    cx = slice(xs.start - x0, xs.stop - x0)
    a = c[cy, cx, 3:4] / 255.0
    img[ys, xs] = (img[ys, xs] * (1 - a) + c[cy, cx, :3] * a).astype(np.uint8)
    neg[ys, xs] |= a[..., 0] > 0.5


def paste_negatives(img: np.ndarray, cutouts: list[np.ndarray], rng: np.random.Generator) -> np.ndarray:
    """1-3 cutouts in the ground band, scaled with the row as perspective would; half the
    time one of them stands in the trajectory strip."""
    neg = np.zeros(img.shape[:2], bool)
    top = IN_H * (1 - GROUND_BAND)
    for j in range(int(rng.integers(1, 4))):
        cut = cutouts[int(rng.integers(0, len(cutouts)))]
        yb = rng.uniform(top + 10, IN_H + 10)
        t = (yb - top) / (IN_H - top)
        height = IN_H * (0.12 + 0.3 * t) * rng.uniform(0.8, 1.25)
        if j == 0 and rng.random() < 0.5:
            xc = IN_W * rng.uniform(*STRIP_COLS)
        else:
            xc = rng.uniform(0, IN_W)
        paste(img, neg, cut, xc, yb, height)
    return neg


def cell_labels(neg: np.ndarray, moving: np.ndarray | None = None) -> np.ndarray:
    """Per feature cell: 1 positive (strip), 2 synthetic negative, 0 unlabeled, -1 ignore.

    A strip cell with a walker in it is not a positive: a robot's trajectory label only
    covers ground it actually drove over, and it would not have driven through a person
    (vtest.avi's fixed camera makes such label noise common). Such cells are ignored,
    not made negatives: the only negatives stay the synthetic ones.
    """
    frac = neg.reshape(FEAT_H, 8, FEAT_W, 8).mean(axis=(1, 3))
    lab = np.zeros((FEAT_H, FEAT_W), np.int64)
    r0 = int(round(FEAT_H * STRIP_ROWS))
    c0, c1 = int(round(FEAT_W * STRIP_COLS[0])), int(round(FEAT_W * STRIP_COLS[1]))
    lab[r0:, c0:c1] = 1
    if moving is not None:
        busy = moving.reshape(FEAT_H, 8, FEAT_W, 8).any(axis=(1, 3))
        lab[(lab == 1) & busy] = -1
    lab[frac > 0] = -1          # a cell partly covered: neither clean positive nor negative
    lab[frac >= 0.5] = 2
    return lab


def jitter(img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    gain = rng.uniform(0.85, 1.15, size=3) * rng.uniform(0.85, 1.15)
    bias = rng.uniform(-12, 12)
    return np.clip(img.astype(np.float32) * gain + bias, 0, 255).astype(np.uint8)


def build(n: int, seed: int, log=print) -> tuple[list[Sample], dict]:
    rng = np.random.default_rng(seed)
    vt_idx = [i for i in range(0, 795, 15) if i not in HELD_OUT_FRAMES]
    vt = read_vtest(vt_idx)
    bg = vtest_background()
    people = people_cutouts(vt, bg)
    cutouts = [load_rgba(REPO / "models/bundled/obstacles" / n_) for n_ in TRAIN_OBSTACLES] + people
    stills = [(np.asarray(Image.open(p).convert("RGB")), w) for p, w in STILLS if p.exists()]
    missing = [str(p) for p, _ in STILLS if not p.exists()]
    if missing:
        raise FileNotFoundError(f"install the Debian packages listed in models/train/README.md: {missing}")
    # Half the samples from vtest.avi (the scene the bundled sample shows), half from stills.
    total_w = sum(w for _, w in stills)
    samples = []
    moving = {i: moving_mask(f, bg) > 0 for i, f in vt.items()}
    for i in range(n):
        if rng.random() < 0.5:
            k = vt_idx[int(rng.integers(0, len(vt_idx)))]
            img, off, mov = random_crop(vt[k], rng, lift=0.3, mask=moving[k])
        else:
            r, acc = rng.uniform(0, total_w), 0.0
            for im, w in stills:
                acc += w
                if r <= acc:
                    break
            img, off, mov = random_crop(im, rng, lift=0.05)
        img = jitter(img, rng).copy()
        # Exactly SYNTH_FRACTION of the samples (every 5th) get synthetic negatives, pasted
        # into the crop (a view, so the canvas gets them too).
        win = img[off[0]:off[0] + IN_H, off[1]:off[1] + IN_W]
        neg = paste_negatives(win, cutouts, rng) if i % round(1 / SYNTH_FRACTION) == 0 else \
            np.zeros(win.shape[:2], bool)
        samples.append(Sample(img, neg, off, mov))
    info = {"vtest_frames": vt_idx, "people_cutouts": len(people), "stills": [str(p) for p, _ in STILLS]}
    log(f"  {n} samples: {len(vt_idx)} vtest frames, {len(stills)} stills, "
        f"{len(cutouts)} cutouts ({len(people)} people), "
        f"{sum(s.neg.any() for s in samples)} with synthetic negatives")
    return samples, info
