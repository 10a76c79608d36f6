#!/usr/bin/python3
"""Build the bundled default model: a tiny LORT-style net, committed under models/bundled/.

    /usr/bin/python3 models/export/make_bundled.py [--out models/bundled]

Same structure as lort.LORT (dilated trunk at output stride 8, PSP pyramid with bins
1/2/3/6, L2-normalised embedding, cosine to a learned center) at a size that keeps the
ONNX file far below 1 MB, so it can live in git and run in the README's first command.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import common  # noqa: E402
import lort  # noqa: E402

SEED = 7
INPUT_HW = (240, 320)
OPSET = 17


class DilatedResidual(nn.Module):
    def __init__(self, ch: int, dilation: int):
        super().__init__()
        self.a = lort.conv_bn_relu(ch, ch, 3, dilation)
        self.b = nn.Sequential(nn.Conv2d(ch, ch, 3, padding=dilation, dilation=dilation, bias=False),
                               nn.BatchNorm2d(ch))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(x + self.b(self.a(x)))


class LortTiny(nn.Module):
    def __init__(self, feat_dim: int = 32):
        super().__init__()
        self.trunk = nn.Sequential(
            nn.Conv2d(3, 16, 3, 2, 1, bias=False), nn.BatchNorm2d(16), nn.ReLU(inplace=True),
            nn.Conv2d(16, 32, 3, 2, 1, bias=False), nn.BatchNorm2d(32), nn.ReLU(inplace=True),
            nn.Conv2d(32, 32, 3, 2, 1, bias=False), nn.BatchNorm2d(32), nn.ReLU(inplace=True),
            DilatedResidual(32, 2),
            DilatedResidual(32, 4),
        )
        trunk_hw = (INPUT_HW[0] // 8, INPUT_HW[1] // 8)
        self.psp = lort.PSPHead(32, trunk_hw, branch_ch=8, out_ch=32)
        self.proj = nn.Conv2d(32, feat_dim, 1)
        self.score = lort.CosineScore(feat_dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.score(self.proj(self.psp(self.trunk(x))))


def synthetic_scene(gen: torch.Generator) -> torch.Tensor:
    """A normalised 'sky over ground' image, so the demo's score map has structure."""
    h, w = INPUT_HW
    rows = torch.linspace(0, 1, h).view(h, 1).expand(h, w)
    sky = torch.tensor([0.5, 0.7, 1.0]).view(3, 1, 1)
    ground = torch.tensor([0.45, 0.4, 0.25]).view(3, 1, 1)
    horizon = torch.sigmoid((rows - 0.45) * 30)
    img = sky * (1 - horizon) + ground * horizon + 0.08 * torch.randn(3, h, w, generator=gen)
    mean = torch.tensor([0.485, 0.456, 0.406]).view(3, 1, 1)
    std = torch.tensor([0.229, 0.224, 0.225]).view(3, 1, 1)
    return ((img - mean) / std).unsqueeze(0).float()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", type=Path, default=HERE.parent / "bundled")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    lort.check_adaptive_pool(in_hw=(INPUT_HW[0] // 8, INPUT_HW[1] // 8))
    torch.manual_seed(SEED)
    model = LortTiny()
    common.randomize_batchnorm(model, torch.Generator().manual_seed(SEED + 1))
    model.eval()
    x = synthetic_scene(torch.Generator().manual_seed(SEED + 2))
    with torch.no_grad():
        # Like LORT's positive center, taken from features of known-traversable cells
        # (the ground rows), so the demo's score map separates ground from sky.
        # Random ReLU features share a large common component; re-centering the
        # projection removes it so the cosine reflects what differs between cells.
        pre = model.proj(model.psp(model.trunk(x)))
        model.proj.bias -= pre[0].mean(dim=(1, 2))
        feats = F.normalize(model.proj(model.psp(model.trunk(x))), dim=1)
        model.score.center.copy_(feats[0, :, -10:, :].mean(dim=(1, 2)))
        y = model(x)

    onnx_path = args.out / "lort_tiny.onnx"
    common.export_onnx(model, x, onnx_path, OPSET, input_name="image", output_name="score")
    common.save_npy(args.out / "lort_tiny_input.npy", x)
    common.save_npy(args.out / "lort_tiny_output.npy", y)
    hist = common.op_histogram(onnx_path)
    print(f"{onnx_path}: {onnx_path.stat().st_size / 1e3:.0f} kB, opset {OPSET}, "
          f"{sum(hist.values())} nodes, {hist.get('BatchNormalization', 0)} BatchNormalization")
    print(f"score {tuple(y.shape)} range [{y.min().item():.4f}, {y.max().item():.4f}]")
    # Rows of the score map, top to bottom: the horizon should show as a change.
    print("row means:", np.round(y[0, 0].mean(dim=1).numpy()[::5], 3).tolist())
    return 0


if __name__ == "__main__":
    sys.exit(main())
