#!/usr/bin/python3
"""Export one acceptance model to ONNX with a fixed input and PyTorch's reference output.

    /usr/bin/python3 models/export/export_acceptance.py --model lort_r50_psp --opset 17 --out DIR

Writes DIR/NAME_opsetN.onnx, DIR/NAME_input.npy and DIR/NAME_output.npy. The reference
output does not depend on the opset, so it is computed once per model. Work whose
outputs exist and are newer than these scripts is skipped.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch
import torch.nn as nn
import torchvision

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import common  # noqa: E402
import lort  # noqa: E402

SEED = 20240611


class OutTensor(nn.Module):
    """Segmentation models return a dict; export only its 'out' tensor."""

    def __init__(self, model: nn.Module):
        super().__init__()
        self.model = model

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.model(x)["out"]


def _vit_b16() -> nn.Module:
    m = torchvision.models.vit_b_16(weights=None)
    # torchvision zero-initialises the classifier, which would make every logit 0 and
    # the comparison meaningless.
    g = torch.Generator().manual_seed(SEED + 1)
    with torch.no_grad():
        m.heads.head.weight.copy_(torch.randn(m.heads.head.weight.shape, generator=g) * 0.02)
        m.heads.head.bias.copy_(torch.randn(m.heads.head.bias.shape, generator=g) * 0.02)
    return m


# name -> (builder, input NCHW shape)
MODELS = {
    "resnet50": (lambda: torchvision.models.resnet50(weights=None), (1, 3, 224, 224)),
    "lort_r50_psp": (lambda: lort.LORT("resnet50", (240, 320)), (1, 3, 240, 320)),
    "lort_r18_psp": (lambda: lort.LORT("resnet18", (240, 320)), (1, 3, 240, 320)),
    "vit_b16": (_vit_b16, (1, 3, 224, 224)),
    "lraspp_mbv3": (lambda: OutTensor(torchvision.models.segmentation.lraspp_mobilenet_v3_large(
        weights=None, weights_backbone=None)), (1, 3, 240, 320)),
}


def build(name: str) -> tuple[nn.Module, torch.Tensor]:
    builder, shape = MODELS[name]
    # Weights come from torch's global RNG inside the constructors.
    torch.manual_seed(SEED)
    model = builder()
    g = torch.Generator().manual_seed(SEED + 2)
    common.randomize_batchnorm(model, g)
    model.eval()
    x = torch.randn(shape, generator=torch.Generator().manual_seed(SEED + 3))
    return model, x


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--model", required=True, choices=sorted(MODELS))
    ap.add_argument("--opset", required=True, type=int)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--force", action="store_true", help="ignore the cache")
    args = ap.parse_args()

    args.out.mkdir(parents=True, exist_ok=True)
    name = args.model
    onnx_path = args.out / f"{name}_opset{args.opset}.onnx"
    in_path = args.out / f"{name}_input.npy"
    out_path = args.out / f"{name}_output.npy"
    sources = [Path(__file__).resolve(), HERE / "lort.py", HERE / "common.py"]

    need_ref = args.force or not common.newer_than([in_path, out_path], sources)
    need_onnx = args.force or not common.newer_than([onnx_path], sources)
    if not need_ref and not need_onnx:
        print(f"{name} opset {args.opset}: up to date")
        return 0

    print(f"{name} opset {args.opset}:", flush=True)
    if name.startswith("lort"):
        lort.check_adaptive_pool()
    with common.Timer("build"):
        model, x = build(name)

    if need_ref:
        with common.Timer("reference forward"), torch.no_grad():
            y = model(x)
        common.save_npy(in_path, x)
        common.save_npy(out_path, y)
        print(f"  output {tuple(y.shape)} range [{y.min().item():.4g}, {y.max().item():.4g}] "
              f"std {y.std().item():.4g}")

    if need_onnx:
        # vit_b16 only exports with autograd on (its no_grad fast path has no symbolic).
        with common.Timer("export + check"):
            common.export_onnx(model, x, onnx_path, args.opset)
        hist = common.op_histogram(onnx_path)
        print(f"  {onnx_path.name}: {onnx_path.stat().st_size / 1e6:.1f} MB, "
              f"{sum(hist.values())} nodes, {hist.get('BatchNormalization', 0)} BatchNormalization")
        print("  ops: " + ", ".join(f"{k} {v}" for k, v in sorted(hist.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
