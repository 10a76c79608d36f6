#!/usr/bin/python3
"""Checks the TFLite port: run the *whole* SSD graph in torch on real photos.

If the port is right (weight layouts, folded BN, SAME padding, ReLU6), the SSD's class
head, which we otherwise ignore, must name what is in the photo (darknet's dog.jpg:
Dog, Bicycle, Car; person.jpg: Person, Dog...). Also prints per-stage activation
statistics: they must stay finite and bounded (ReLU6) rather than drift.

    /usr/bin/python3 models/train/check_backbone.py --tflite PATH/objectron_solution_packed_assets.data
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parent))
import backbone  # noqa: E402
import tflite_reader as tr  # noqa: E402

DEFAULT_IMAGES = ["/usr/share/darknet/data/dog.jpg", "/usr/share/darknet/data/person.jpg",
                  "/usr/share/darknet/data/horses.jpg", "/usr/share/darknet/data/giraffe.jpg"]


def run_full_graph(tflite: bytes, x: torch.Tensor) -> tuple[np.ndarray, dict]:
    """Runs every op of the SSD (conv, add, reshape, concat, logistic); NCHW for 4-D."""
    tensors, ops, ins, outs = tr.load(tflite)
    const = {i: t.data for i, t in enumerate(tensors) if t.data is not None}
    env = {ins[0]: x}
    stats = {}
    for op in ops:
        if op.op == "DEQUANTIZE":
            const[op.outputs[0]] = const[op.inputs[0]].astype(np.float32)
            continue
        o = op.outputs[0]
        if op.op in ("CONV_2D", "DEPTHWISE_CONV_2D"):
            m = backbone.SamePadConv(const[op.inputs[1]], const[op.inputs[2]], op.op == "DEPTHWISE_CONV_2D",
                                     tr.conv_options(op))
            env[o] = m(env[op.inputs[0]])
            stats[tensors[o].name] = (float(env[o].abs().max()), float(env[o].std()))
        elif op.op == "ADD":
            env[o] = env[op.inputs[0]] + env[op.inputs[1]]
        elif op.op == "RESHAPE":
            v = env[op.inputs[0]]
            if v.dim() == 4:
                v = v.permute(0, 2, 3, 1)  # back to TFLite's NHWC before flattening
            env[o] = v.reshape(tensors[o].shape)
        elif op.op == "CONCATENATION":
            axis = op.options.scalar(0, "i")
            env[o] = torch.cat([env[i] for i in op.inputs], dim=axis)
        elif op.op == "LOGISTIC":
            env[o] = torch.sigmoid(env[op.inputs[0]])
        else:
            raise ValueError(op.op)
    names = [tensors[i].name for i in outs]
    cls = env[outs[names.index("raw_outputs/class_predictions")]]
    return torch.sigmoid(cls)[0].numpy(), stats


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--tflite", type=Path, required=True)
    ap.add_argument("images", nargs="*", default=DEFAULT_IMAGES)
    args = ap.parse_args()
    raw = args.tflite.read_bytes()
    labels = raw[:backbone.TFLITE_RANGE[0]].decode().split("\n") if args.tflite.name == backbone.PACKED_NAME \
        else None
    tfl = backbone.load_tflite(args.tflite)
    for path in args.images:
        img = Image.open(path).convert("RGB").resize((300, 300), Image.BILINEAR)
        x = torch.from_numpy(np.asarray(img, dtype=np.float32) / 127.5 - 1).permute(2, 0, 1)[None]
        with torch.no_grad():
            scores, stats = run_full_graph(tfl, x)
        best = scores.max(axis=0)  # per class, over all anchors
        top = np.argsort(-best)[:4]
        desc = ", ".join(f"{labels[c] if labels else c}={best[c]:.2f}" for c in top)
        peak = max(v[0] for v in stats.values())
        print(f"{Path(path).name}: top classes {desc}; max |activation| over convs {peak:.1f}")
    for name in (backbone.STRIDE8, backbone.STRIDE16):
        print("feature", name.split("/")[-2])
    return 0


if __name__ == "__main__":
    sys.exit(main())
