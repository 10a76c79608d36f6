"""Frozen backbone: the first stages of MediaPipe's SSD-MobileNetV2 (Open Images), ported to torch.

The weights come from the TFLite file inside the npm package @mediapipe/objectron
(Apache-2.0): `objectron_solution_packed_assets.data`, bytes 184 .. 9 987 912, is
`object_detection_ssd_mobilenetv2_oidv4_fp16.tflite`. Its weights are fp16 constants
behind DEQUANTIZE ops; BatchNorm is already folded into each conv's bias; ReLU6 is a
fused activation. We walk the graph in execution order and rebuild every op up to a
chosen tensor as torch modules, so the port follows what the graph says rather than
what MobileNetV2 is supposed to look like.

TF 'SAME' padding with stride 2 pads only bottom/right when the input is even; torch's
Conv2d pads symmetrically, so such convs get an explicit F.pad (the exporter later folds
it back into the ONNX Conv's pads). Input: RGB, x / 127.5 - 1 (the SSD's normalisation).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

import tflite_reader as tr

PACKED_NAME = "objectron_solution_packed_assets.data"
TFLITE_RANGE = (184, 9_987_912)
# Block outputs used as features: stride 8 (32 ch) and stride 16 (96 ch).
STRIDE8 = "FeatureExtractor/MobilenetV2/expanded_conv_5/add"
STRIDE16 = "FeatureExtractor/MobilenetV2/expanded_conv_12/add"
# The runtime's preprocessing that produces x / 127.5 - 1 from 8-bit RGB.
PREPROCESS = {"scale": 1 / 255, "mean": (0.5, 0.5, 0.5), "std": (0.5, 0.5, 0.5)}


def load_tflite(path: Path) -> bytes:
    data = path.read_bytes()
    if path.name == PACKED_NAME:
        data = data[TFLITE_RANGE[0]:TFLITE_RANGE[1]]
    return data


class SamePadConv(nn.Module):
    """A TFLite CONV_2D / DEPTHWISE_CONV_2D with 'SAME' padding and a fused activation."""

    def __init__(self, weight: np.ndarray, bias: np.ndarray, depthwise: bool, opts: dict):
        super().__init__()
        if depthwise:  # TFLite [1, kh, kw, C*mult] -> torch [C*mult, 1, kh, kw]
            if opts["depth_multiplier"] != 1:
                raise ValueError("depth_multiplier != 1 not supported")
            w = weight.transpose(3, 0, 1, 2)
            groups = w.shape[0]
        else:  # TFLite OHWI -> torch OIHW
            w = weight.transpose(0, 3, 1, 2)
            groups = 1
        if opts["dilation"] != (1, 1):
            raise ValueError("dilated convs not supported")
        self.k = w.shape[2:]
        self.stride = opts["stride"]
        self.same = opts["padding"] == "SAME"
        self.conv = nn.Conv2d(w.shape[1] * groups, w.shape[0], tuple(self.k), self.stride, 0, groups=groups)
        with torch.no_grad():
            self.conv.weight.copy_(torch.from_numpy(np.ascontiguousarray(w, dtype=np.float32)))
            self.conv.bias.copy_(torch.from_numpy(bias.astype(np.float32)))
        self.act = opts["activation"]

    def pads(self, h: int, w: int) -> tuple[int, int, int, int]:
        if not self.same:
            return (0, 0, 0, 0)
        out = []
        for n, k, s in ((w, self.k[1], self.stride[1]), (h, self.k[0], self.stride[0])):
            o = -(-n // s)
            total = max((o - 1) * s + k - n, 0)
            out += [total // 2, total - total // 2]  # TF puts the odd pixel at the end
        return tuple(out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # int(): the model is exported for one input size, so the pads become constants
        # (a traced Shape chain would keep a Pad node the exporter cannot fold).
        p = self.pads(int(x.shape[2]), int(x.shape[3]))
        if p[0] == p[1] and p[2] == p[3]:
            y = F.conv2d(x, self.conv.weight, self.conv.bias, self.stride, (p[2], p[0]), 1, self.conv.groups)
        else:
            y = self.conv(F.pad(x, p))
        if self.act == "relu6":
            y = torch.clamp(y, 0.0, 6.0)
        elif self.act == "relu":
            y = F.relu(y)
        return y


class TFLiteTrunk(nn.Module):
    """The TFLite graph from its input up to the tensors in `outputs`, op for op."""

    def __init__(self, tflite: bytes, outputs: list[str]):
        super().__init__()
        tensors, ops, ins, _ = tr.load(tflite)
        names = [t.name for t in tensors]
        want = {names.index(o) for o in outputs}
        # DEQUANTIZE turns fp16 constants into fp32 tensors; resolve them to arrays.
        const: dict[int, np.ndarray] = {i: t.data for i, t in enumerate(tensors) if t.data is not None}
        self.input_index = ins[0]
        self.steps: list[tuple[str, list[int], int]] = []
        mods = []
        done: set[int] = {ins[0]}
        for op in ops:
            if want <= done:
                break
            if op.op == "DEQUANTIZE":
                const[op.outputs[0]] = const[op.inputs[0]].astype(np.float32)
                continue
            if op.op in ("CONV_2D", "DEPTHWISE_CONV_2D"):
                m = SamePadConv(const[op.inputs[1]], const[op.inputs[2]], op.op == "DEPTHWISE_CONV_2D",
                                tr.conv_options(op))
                self.steps.append(("conv", [op.inputs[0]], op.outputs[0]))
                mods.append(m)
            elif op.op == "ADD":
                if op.options is not None and op.options.scalar(0, "b") != 0:
                    raise ValueError("ADD with a fused activation not supported")
                self.steps.append(("add", list(op.inputs), op.outputs[0]))
                mods.append(nn.Identity())
            else:
                raise ValueError(f"op {op.op} (#{op.index}) before the requested outputs")
            done.add(op.outputs[0])
        if not want <= done:
            raise ValueError(f"tensors not found: {[names[i] for i in want - done]}")
        self.mods = nn.ModuleList(mods)
        self.out_index = [names.index(o) for o in outputs]
        for p in self.parameters():
            p.requires_grad_(False)

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        env = {self.input_index: x}
        for (kind, ins, out), m in zip(self.steps, self.mods):
            if kind == "conv":
                env[out] = m(env[ins[0]])
            else:
                env[out] = env[ins[0]] + env[ins[1]]
        return [env[i] for i in self.out_index]


def build(tflite_path: Path) -> TFLiteTrunk:
    trunk = TFLiteTrunk(load_tflite(tflite_path), [STRIDE8, STRIDE16])
    trunk.eval()
    return trunk
