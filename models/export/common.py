"""Shared helpers for the export scripts: seeding, BN randomisation, ONNX export + checks."""
from __future__ import annotations

import collections
import os
import time
import warnings
from pathlib import Path

import numpy as np
import onnx
import torch
import torch.nn as nn


def randomize_batchnorm(model: nn.Module, gen: torch.Generator) -> int:
    """Give every BatchNorm non-trivial statistics and affine parameters.

    Default init (mean 0, var 1, weight 1, bias 0) makes BN the identity, which would
    let a broken BN-folding pass in the importer go unnoticed. The ranges keep the
    per-layer gain near 1 so activations neither vanish nor explode with depth.
    """
    n = 0
    for m in model.modules():
        if isinstance(m, nn.modules.batchnorm._BatchNorm):
            c = m.num_features
            with torch.no_grad():
                m.running_mean.copy_(torch.randn(c, generator=gen) * 0.1)
                m.running_var.copy_(torch.rand(c, generator=gen) * 1.0 + 0.5)
                m.weight.copy_(torch.rand(c, generator=gen) * 0.5 + 0.5)
                m.bias.copy_(torch.randn(c, generator=gen) * 0.1)
            n += 1
    return n


def newer_than(outputs: list[Path], sources: list[Path]) -> bool:
    """True if every output exists and is newer than every source (the cache is valid)."""
    if not all(p.exists() for p in outputs):
        return False
    oldest_out = min(p.stat().st_mtime for p in outputs)
    return all(oldest_out > s.stat().st_mtime for s in sources)


def export_onnx(model: nn.Module, example: torch.Tensor, path: Path, opset: int,
                input_name: str = "input", output_name: str = "output") -> None:
    model.eval()
    tmp = path.with_suffix(".onnx.tmp")
    with warnings.catch_warnings():
        # PRESERVE on an eval-mode model is what we want (BN nodes stay so the importer
        # folds them); torch warns about constant folding under PRESERVE regardless.
        warnings.filterwarnings("ignore", message=".*constant folding.*")
        warnings.filterwarnings("ignore", category=UserWarning, module="torch.onnx")
        torch.onnx.export(model, (example,), str(tmp), opset_version=opset,
                          training=torch.onnx.TrainingMode.PRESERVE, do_constant_folding=True,
                          input_names=[input_name], output_names=[output_name])
    onnx.checker.check_model(onnx.load(str(tmp)))
    os.replace(tmp, path)  # a half-written file never looks like a valid cache entry


def op_histogram(path: Path) -> collections.Counter:
    m = onnx.load(str(path), load_external_data=False)
    return collections.Counter(n.op_type for n in m.graph.node)


def save_npy(path: Path, t: torch.Tensor) -> None:
    tmp = path.with_name(path.name + ".tmp.npy")
    np.save(tmp, np.ascontiguousarray(t.detach().cpu().numpy()))
    os.replace(tmp, path)


class Timer:
    def __init__(self, what: str):
        self.what = what

    def __enter__(self):
        self.t0 = time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.seconds = time.perf_counter() - self.t0
        print(f"  {self.what}: {self.seconds:.1f} s", flush=True)
