#!/usr/bin/python3
"""Trains the bundled demo model models/bundled/synet_demo.onnx (CPU, deterministic).

    /usr/bin/python3 models/train/train_demo.py --tflite /tmp/objectron/package/objectron_solution_packed_assets.data

Frozen backbone: MediaPipe's SSD-MobileNetV2 (Open Images) up to stride 16 (backbone.py).
Head: stride-16 features upsampled onto the stride-8 ones, a 1x1 reduction, a PSP pyramid
(bins 1/2/3/6), a 1x1 projection to D = 32, L2-normalised; the exported output `score` is
the cosine to the positive center (losses.py has the SyNeT objective). The backbone is
frozen, so its features are computed once per training crop (and its mirror) and cached;
only the head trains. See models/train/README.md.
"""
from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import onnx
import torch
import torch.nn as nn
import torch.nn.functional as F

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "export"))

import backbone  # noqa: E402
import common  # noqa: E402
import data  # noqa: E402
import losses  # noqa: E402
import lort  # noqa: E402
import onnx_fix  # noqa: E402

SEED = 7
FEAT_DIM = 32
K_NEG = 4
OPSET = 17
# Only the global bin of LORT's pyramid: the 2/3/6 bins tell the head *where* a cell is,
# and since the trajectory strip is always at the bottom centre the head then learns
# "bottom centre = traversable" instead of what the ground looks like (tried: AUROC 0.69
# on the sample, every corridor cell blocked). A global bin carries context, not position.
PSP_BINS = (1,)


class Head(nn.Module):
    def __init__(self, feat_dim: int = FEAT_DIM):
        super().__init__()
        hw = (data.FEAT_H, data.FEAT_W)
        self.hw = hw
        self.reduce = lort.conv_bn_relu(32 + 96, 48, 1)
        self.psp = lort.PSPHead(48, hw, bins=PSP_BINS, branch_ch=8, out_ch=48)
        self.proj = nn.Conv2d(48, feat_dim, 1)

    def forward(self, s8: torch.Tensor, s16: torch.Tensor) -> torch.Tensor:
        up = F.interpolate(s16, size=self.hw, mode="bilinear", align_corners=False)
        return F.normalize(self.proj(self.psp(self.reduce(torch.cat([s8, up], dim=1)))), dim=1)


class DemoModel(nn.Module):
    """What is exported: image -> cosine score to the positive center, [1, 1, H/8, W/8]."""

    def __init__(self, trunk: nn.Module, head: Head, c_pos: torch.Tensor):
        super().__init__()
        self.trunk, self.head = trunk, head
        self.score = lort.CosineScore(c_pos.numel())
        with torch.no_grad():
            self.score.center.copy_(c_pos)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        s8, s16 = self.trunk(x)
        return self.score(self.head(s8, s16))


def to_tensor(img: np.ndarray) -> torch.Tensor:
    """8-bit RGB HxWx3 -> the backbone's input (x / 127.5 - 1), 1x3xHxW."""
    p = backbone.PREPROCESS
    x = torch.from_numpy(img.astype(np.float32) * p["scale"]).permute(2, 0, 1)
    x = (x - torch.tensor(p["mean"]).view(3, 1, 1)) / torch.tensor(p["std"]).view(3, 1, 1)
    return x[None].contiguous()


@torch.no_grad()
def cache_features(trunk: nn.Module, samples: list, batch: int = 4):
    """Backbone features of each canvas and of its mirror, cut to the crop's window:
    [N, 2, C, FEAT_H, FEAT_W] at stride 8 and [N, 2, C, FEAT_H / 2, FEAT_W / 2] at stride 16."""
    s8s, s16s, labels = [], [], []
    for i in range(0, len(samples), batch):
        chunk = samples[i:i + batch]
        x = torch.cat([to_tensor(s.image) for s in chunk])
        a8, a16 = trunk(torch.cat([x, torch.flip(x, dims=[3])]))
        n = len(chunk)
        for j, s in enumerate(chunk):
            oy, ox = s.offset[0] // 8, s.offset[1] // 8
            oxm = (data.CANVAS_W - data.IN_W) // 8 - ox  # the window's place in the mirror
            win8 = [a8[j, :, oy:oy + data.FEAT_H, ox:ox + data.FEAT_W],
                    a8[n + j, :, oy:oy + data.FEAT_H, oxm:oxm + data.FEAT_W]]
            win16 = [a16[j, :, oy // 2:oy // 2 + data.FEAT_H // 2, ox // 2:ox // 2 + data.FEAT_W // 2],
                     a16[n + j, :, oy // 2:oy // 2 + data.FEAT_H // 2, oxm // 2:oxm // 2 + data.FEAT_W // 2]]
            s8s.append(torch.stack(win8))
            s16s.append(torch.stack(win16))
            labels.append(torch.from_numpy(data.cell_labels(s.neg, s.moving)))
    return torch.stack(s8s), torch.stack(s16s), torch.stack(labels)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--tflite", type=Path, required=True,
                    help="objectron_solution_packed_assets.data from `npm pack @mediapipe/objectron`")
    ap.add_argument("--out", type=Path, default=HERE.parent / "bundled")
    ap.add_argument("--samples", type=int, default=640)
    ap.add_argument("--steps", type=int, default=1200)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--ckpt", type=Path, default=Path("/tmp/synet_demo_head.pt"),
                    help="trained head + centers are saved here")
    ap.add_argument("--cache", type=Path, default=None,
                    help="save the backbone features here / reuse them if the file exists "
                         "(same --samples and code, or delete it)")
    ap.add_argument("--export-only", action="store_true",
                    help="skip training: load --ckpt, export the ONNX and the reference .npy files")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(SEED)
    t_start = time.perf_counter()

    trunk = backbone.build(args.tflite)
    if args.export_only:
        ck = torch.load(args.ckpt)
        head = Head()
        head.load_state_dict(ck["head"])
        head.eval()
        export(args, DemoModel(trunk, head, ck["c_pos"]).eval())
        return 0
    cache = args.cache
    if cache is not None and cache.exists():
        s8, s16, labels = torch.load(cache)
        print(f"  features from {cache}")
    else:
        with common.Timer("data"):
            samples, _ = data.build(args.samples, SEED)
        with common.Timer("backbone features (cached)"):
            s8, s16, labels = cache_features(trunk, samples)
        if cache is not None:
            torch.save((s8, s16, labels), cache)
    print(f"  positives {int((labels == 1).sum())}, synthetic negatives {int((labels == 2).sum())}, "
          f"unlabeled {int((labels == 0).sum())} cells")

    head = Head()
    c_pos = nn.Parameter(F.normalize(torch.randn(FEAT_DIM), dim=0))
    c_neg = nn.Parameter(F.normalize(torch.randn(K_NEG, FEAT_DIM), dim=1))
    params = list(head.parameters()) + [c_pos, c_neg]
    opt = torch.optim.Adam(params, lr=2e-3, weight_decay=1e-5)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, args.steps)
    gen = torch.Generator().manual_seed(SEED + 1)
    n = s8.shape[0]
    head.train()
    with common.Timer("head training"):
        for step in range(args.steps):
            idx = torch.randint(0, n, (args.batch,), generator=gen)
            view = torch.randint(0, 2, (args.batch,), generator=gen)  # which of the pair is the anchor
            a8, a16 = s8[idx, view], s16[idx, view]
            b8, b16 = s8[idx, 1 - view], s16[idx, 1 - view]
            lab = labels[idx].clone()
            # Labels belong to the unflipped crop; flip them for anchors that are mirrors.
            lab[view == 1] = torch.flip(lab[view == 1], dims=[2])
            f = head(torch.cat([a8, b8]), torch.cat([a16, b16]))
            fa, fb = f[:args.batch], torch.flip(f[args.batch:], dims=[3])
            loss, parts = losses.synet_loss(fa, fb, lab, c_pos, c_neg, gen=gen)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            if step % 100 == 0 or step == args.steps - 1:
                print(f"  step {step:5d} loss {loss.item():.4f} " +
                      " ".join(f"{k} {v:.3f}" for k, v in parts.items()), flush=True)
    head.eval()
    model = DemoModel(trunk, head, F.normalize(c_pos.detach(), dim=0))
    model.eval()
    torch.save({"head": head.state_dict(), "c_pos": F.normalize(c_pos.detach(), dim=0),
                "c_neg": F.normalize(c_neg.detach(), dim=1)}, args.ckpt)

    with torch.no_grad():
        cn = F.normalize(c_neg, dim=1)
        print("  cos(c_neg, c_pos):", np.round((cn @ F.normalize(c_pos, dim=0)).numpy(), 3).tolist())
        sc = model.score(head(s8[:, 0], s16[:, 0]))[:, 0]
        for name, v in (("positive", 1), ("synthetic negative", 2), ("unlabeled", 0)):
            sel = sc[labels == v]
            print(f"  train score on {name} cells: mean {sel.mean():.3f}, p10 {sel.quantile(0.1):.3f}, "
                  f"p90 {sel.quantile(0.9):.3f}")

    print(f"training total {time.perf_counter() - t_start:.0f} s")
    export(args, model)
    return 0


def export(args, model: DemoModel) -> None:
    """ONNX (Pads folded, preprocessing metadata) + a reference input/output pair from PyTorch."""
    args.out.mkdir(parents=True, exist_ok=True)
    onnx_path = args.out / "synet_demo.onnx"
    ref_img = HERE.parent / "bundled/sample/images"
    ref = sorted(ref_img.glob("*.jpg"))
    if ref:
        from PIL import Image
        x = to_tensor(np.asarray(Image.open(ref[-1]).convert("RGB").resize((data.IN_W, data.IN_H),
                                                                                Image.BILINEAR)))
    else:
        raise FileNotFoundError(f"{ref_img}: run make_sample.py first (the reference input is its last frame)")
    with torch.no_grad():
        y = model(x)
    tmp = onnx_path.with_suffix(".tmp.onnx")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore")  # the tracer's notes on SAME padding's Python ints
        # EVAL mode: torch folds the head's BatchNorm and constant-folds what it can.
        torch.onnx.export(model, (x,), str(tmp), opset_version=OPSET, training=torch.onnx.TrainingMode.EVAL,
                          do_constant_folding=True, input_names=["image"], output_names=["score"])
    m = onnx.load(str(tmp))
    tmp.unlink()
    folded = onnx_fix.fold_pads_into_convs(m)
    p = backbone.PREPROCESS
    onnx_fix.set_metadata(m, {
        "preprocess.size": f"{data.IN_W}x{data.IN_H}", "preprocess.resize": "stretch",
        "preprocess.channels": "RGB", "preprocess.scale": f"{p['scale']:.9g}",
        "preprocess.mean": ",".join(f"{v:g}" for v in p["mean"]),
        "preprocess.std": ",".join(f"{v:g}" for v in p["std"]), "preprocess.pad": "0"})
    m.doc_string = ("SyNeT demo model (not a field model): frozen SSD-MobileNetV2 (Open Images, "
                    "MediaPipe objectron, Apache-2.0) + LORT-style head; see models/train/README.md")
    onnx.checker.check_model(m)
    onnx.save(m, str(onnx_path))
    common.save_npy(args.out / "synet_demo_input.npy", x)
    common.save_npy(args.out / "synet_demo_output.npy", y)
    print(f"{onnx_path}: {onnx_path.stat().st_size / 1e6:.2f} MB, {len(m.graph.node)} nodes, "
          f"{folded} Pad nodes folded into Conv; score {tuple(y.shape)} "
          f"range [{y.min():.3f}, {y.max():.3f}]")


if __name__ == "__main__":
    sys.exit(main())
