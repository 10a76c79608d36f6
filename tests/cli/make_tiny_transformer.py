#!/usr/bin/env python3
"""Writes a tiny ViT-like ONNX model for the INT8 linear-layer CLI test.

Patch embedding (4x4 conv, stride 4) on a 1x3x32x32 image -> 64 tokens of 32
features -> 2 pre-norm encoder blocks (LayerNorm, qkv Linear, 2-head attention,
output Linear + residual, LayerNorm, Linear-GELU-Linear MLP + residual) ->
LayerNorm -> mean over tokens -> Linear head (10 logits). Random weights with a
fixed seed: the test judges INT8 against FP32 on the same model, not accuracy.
Linear layers on [1, 64, 32] export as MatMul + Add, the head on [1, 32] as
Gemm (transB = 1). Carries the preprocessing metadata `synet calibrate` reads.

usage: make_tiny_transformer.py OUT.onnx      (needs torch and onnx: Debian's /usr/bin/python3)
"""
import sys

import torch
from torch import nn

import tiny_onnx_export

DIM, HEADS, TOKENS_SIDE, PATCH = 32, 2, 8, 4


class Block(nn.Module):
    def __init__(self):
        super().__init__()
        self.ln1 = nn.LayerNorm(DIM)
        self.qkv = nn.Linear(DIM, 3 * DIM)
        self.proj = nn.Linear(DIM, DIM)
        self.ln2 = nn.LayerNorm(DIM)
        self.fc1 = nn.Linear(DIM, 2 * DIM)
        self.fc2 = nn.Linear(2 * DIM, DIM)

    def forward(self, x):
        b, t, d = x.shape
        qkv = self.qkv(self.ln1(x)).reshape(b, t, 3, HEADS, d // HEADS).permute(2, 0, 3, 1, 4)
        q, k, v = qkv[0], qkv[1], qkv[2]
        att = torch.softmax(q @ k.transpose(-2, -1) * (d // HEADS) ** -0.5, dim=-1)
        x = x + self.proj((att @ v).transpose(1, 2).reshape(b, t, d))
        return x + self.fc2(nn.functional.gelu(self.fc1(self.ln2(x))))


class TinyViT(nn.Module):
    def __init__(self):
        super().__init__()
        self.patch = nn.Conv2d(3, DIM, PATCH, stride=PATCH)
        self.pos = nn.Parameter(torch.randn(1, TOKENS_SIDE * TOKENS_SIDE, DIM) * 0.1)
        self.blocks = nn.Sequential(Block(), Block())
        self.ln = nn.LayerNorm(DIM)
        self.head = nn.Linear(DIM, 10)

    def forward(self, image):
        x = self.patch(image).flatten(2).transpose(1, 2) + self.pos
        x = self.ln(self.blocks(x))
        return self.head(x.mean(dim=1))


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    torch.manual_seed(0)
    model = TinyViT().eval()
    image = torch.rand(1, 3, TOKENS_SIDE * PATCH, TOKENS_SIDE * PATCH)
    tiny_onnx_export.export(model, image, sys.argv[1], 'image', 'logits')


if __name__ == '__main__':
    main()
