#!/usr/bin/env python3
"""Writes a tiny CNN with the layers whose INT8 / FP32 fast paths came from the
lort_r50_psp profile, for a CLI test that runs them end to end and counts heap
allocations per run:

  7x7 stride-2 stem over 3 channels + BN + ReLU   (INT8: space-to-depth)
  3x3 stride-2 MaxPool                             (INT8: uint8 MaxPool)
  3x3 conv + ReLU, 1x1 conv + ReLU
  P @ x with a constant pooling matrix P [4, H]    (MatMul, constant A over a batch)
  L2 norm over channels                            (ReduceL2 over [outer, red, inner])

on a 1x3x64x80 image. Random weights with a fixed seed: the test judges INT8
against FP32 on the same model. Carries the preprocessing metadata
`synet calibrate` reads.

usage: make_tiny_stem_cnn.py OUT.onnx      (needs torch and onnx: Debian's /usr/bin/python3)
"""
import sys

import torch
from torch import nn

import tiny_onnx_export


class TinyStemCnn(nn.Module):
    def __init__(self):
        super().__init__()
        self.stem = nn.Sequential(nn.Conv2d(3, 16, 7, stride=2, padding=3, bias=False), nn.BatchNorm2d(16),
                                  nn.ReLU())
        self.pool = nn.MaxPool2d(3, stride=2, padding=1)
        self.body = nn.Sequential(nn.Conv2d(16, 16, 3, padding=1), nn.ReLU(), nn.Conv2d(16, 32, 1), nn.ReLU())
        # Average over 4 bands of the 16 rows, as the PSP head's pooling MatMul.
        self.register_buffer('bands', torch.kron(torch.eye(4), torch.full((1, 4), 0.25)))

    def forward(self, image):
        x = self.body(self.pool(self.stem(image)))
        x = torch.matmul(self.bands, x)
        return torch.norm(x, p=2, dim=1, keepdim=True)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    torch.manual_seed(0)
    model = TinyStemCnn().eval()
    with torch.no_grad():
        model.stem[1].running_mean.uniform_(-0.2, 0.2)
        model.stem[1].running_var.uniform_(0.5, 1.5)
    image = torch.rand(1, 3, 64, 80)
    tiny_onnx_export.export(model, image, sys.argv[1], 'image', 'score')


if __name__ == '__main__':
    main()
