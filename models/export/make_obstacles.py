#!/usr/bin/env python3
"""Procedural obstacle cutouts (RGBA PNG) for `synet synth`: a traffic cone, a
crate, a rock and a post. Drawn here, so they carry no third-party licence;
deterministic (fixed seed). Usage: make_obstacles.py OUT_DIR"""
import sys

import numpy as np
from PIL import Image, ImageDraw, ImageFilter

rng = np.random.default_rng(7)


def textured(size, base, amp):
    h, w = size
    noise = rng.normal(0, amp, (h, w, 1))
    return np.clip(np.array(base, np.float32)[None, None, :] + noise, 0, 255).astype(np.uint8)


def save(name, rgb, alpha, out):
    a = Image.fromarray(alpha).filter(ImageFilter.GaussianBlur(0.8))  # soft edge for alpha blending
    img = Image.fromarray(rgb).convert("RGBA")
    img.putalpha(a)
    img.save(f"{out}/{name}.png", optimize=True)


def main(out):
    # Cone: orange with a white band, 48 x 64.
    rgb = textured((64, 48), (235, 110, 20), 12)
    rgb[28:36] = textured((8, 48), (240, 240, 240), 8)
    m = Image.new("L", (48, 64), 0)
    ImageDraw.Draw(m).polygon([(24, 0), (44, 60), (4, 60)], fill=255)
    ImageDraw.Draw(m).rectangle([0, 58, 47, 63], fill=255)
    save("cone", rgb, np.array(m), out)
    # Crate: brown planks, 64 x 56.
    rgb = textured((56, 64), (140, 95, 55), 18)
    for y in range(0, 56, 11):
        rgb[y:y + 2] = (90, 60, 35)
    save("crate", rgb, np.full((56, 64), 255, np.uint8), out)
    # Rock: grey blob, 72 x 48.
    rgb = textured((48, 72), (120, 118, 112), 22)
    m = Image.new("L", (72, 48), 0)
    ImageDraw.Draw(m).ellipse([2, 6, 70, 47], fill=255)
    save("rock", rgb, np.array(m), out)
    # Post: dark, tall, 16 x 72.
    rgb = textured((72, 16), (50, 50, 55), 10)
    rgb[8:14] = (230, 200, 30)
    save("post", rgb, np.full((72, 16), 255, np.uint8), out)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "models/bundled/obstacles")
