"""LORT-style traversability network: dilated ResNet trunk + PSP head + cosine score.

The score at each output cell is the cosine similarity between a 128-d L2-normalised
feature and a learned "traversable" center, so it lies in [-1, 1].

PyTorch 1.13's ONNX exporter refuses nn.AdaptiveAvgPool2d when the input size is not
a multiple of the output size, so the pyramid bins are built from ops that export:
an AvgPool2d where the adaptive bins happen to be uniform (same size, same step),
otherwise a constant pooling matrix applied with two MatMuls. `check_adaptive_pool`
proves both against nn.AdaptiveAvgPool2d.
"""
from __future__ import annotations

import math

import torch
import torch.nn as nn
import torch.nn.functional as F
import torchvision


def adaptive_bins(n: int, o: int) -> list[tuple[int, int]]:
    # The same bin edges ATen's adaptive_avg_pool2d uses.
    return [((i * n) // o, -((-(i + 1) * n) // o)) for i in range(o)]


def uniform_kernel_stride(n: int, o: int) -> tuple[int, int] | None:
    """(kernel, stride) if AvgPool with no padding reproduces the adaptive bins."""
    bins = adaptive_bins(n, o)
    k = bins[0][1] - bins[0][0]
    s = bins[1][0] - bins[0][0] if o > 1 else 1
    if all(b == (i * s, i * s + k) for i, b in enumerate(bins)):
        return k, s
    return None


def pooling_matrix(n: int, o: int) -> torch.Tensor:
    m = torch.zeros(o, n)
    for i, (a, b) in enumerate(adaptive_bins(n, o)):
        m[i, a:b] = 1.0 / (b - a)
    return m


class FixedAdaptiveAvgPool2d(nn.Module):
    """AdaptiveAvgPool2d for one fixed input size, built from exportable ops."""

    def __init__(self, in_hw: tuple[int, int], bins: int):
        super().__init__()
        h, w = in_hw
        kh, kw = uniform_kernel_stride(h, bins), uniform_kernel_stride(w, bins)
        self.pool = None
        if kh is not None and kw is not None:
            self.pool = nn.AvgPool2d(kernel_size=(kh[0], kw[0]), stride=(kh[1], kw[1]))
        else:
            # pooled = Ph @ X @ Pw^T, batched over N and C by MatMul broadcasting.
            self.register_buffer("ph", pooling_matrix(h, bins))
            self.register_buffer("pwt", pooling_matrix(w, bins).t().contiguous())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.pool is not None:
            return self.pool(x)
        return torch.matmul(self.ph, torch.matmul(x, self.pwt))


def conv_bn_relu(cin: int, cout: int, k: int, dilation: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, k, padding=dilation * (k // 2), dilation=dilation, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
    )


class PSPHead(nn.Module):
    def __init__(self, cin: int, in_hw: tuple[int, int], bins=(1, 2, 3, 6), branch_ch: int = 512,
                 out_ch: int = 512):
        super().__init__()
        self.in_hw = in_hw
        self.pools = nn.ModuleList([FixedAdaptiveAvgPool2d(in_hw, b) for b in bins])
        self.branches = nn.ModuleList([conv_bn_relu(cin, branch_ch, 1) for _ in bins])
        self.fuse = conv_bn_relu(cin + branch_ch * len(bins), out_ch, 3)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        feats = [x]
        for pool, branch in zip(self.pools, self.branches):
            y = branch(pool(x))
            feats.append(F.interpolate(y, size=self.in_hw, mode="bilinear", align_corners=False))
        return self.fuse(torch.cat(feats, dim=1))


class CosineScore(nn.Module):
    """L2-normalise features over channels, dot with a normalised learned center."""

    def __init__(self, dim: int):
        super().__init__()
        self.center = nn.Parameter(torch.randn(dim))

    def forward(self, f: torch.Tensor) -> torch.Tensor:
        f = F.normalize(f, dim=1)
        c = F.normalize(self.center, dim=0).view(1, -1, 1, 1)
        return torch.sum(f * c, dim=1, keepdim=True)


class DilatedBasicBlock(nn.Module):
    """torchvision's BasicBlock refuses dilation > 1, so ResNet-18 gets its own."""

    def __init__(self, cin: int, cout: int, stride: int, dilation: int):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, padding=dilation, dilation=dilation, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, padding=dilation, dilation=dilation, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.down = None
        if stride != 1 or cin != cout:
            self.down = nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        idt = x if self.down is None else self.down(x)
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return F.relu(y + idt)


class DilatedResNet18(nn.Module):
    out_channels = 512

    def __init__(self):
        super().__init__()
        self.stem = nn.Sequential(
            nn.Conv2d(3, 64, 7, 2, 3, bias=False), nn.BatchNorm2d(64), nn.ReLU(inplace=True),
            nn.MaxPool2d(3, 2, 1))
        layers = []
        cin, dil = 64, 1
        # (channels, stride, dilation): layers 3-4 trade stride for dilation -> output stride 8.
        # As torchvision's _make_layer does for Bottleneck, the first block of a
        # dilated stage keeps the previous stage's dilation.
        for cout, stride, d in [(64, 1, 1), (128, 2, 1), (256, 1, 2), (512, 1, 4)]:
            layers.append(DilatedBasicBlock(cin, cout, stride, dil))
            layers.append(DilatedBasicBlock(cout, cout, 1, d))
            cin, dil = cout, d
        self.layers = nn.Sequential(*layers)
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.layers(self.stem(x))


class DilatedResNet50(nn.Module):
    out_channels = 2048

    def __init__(self):
        super().__init__()
        r = torchvision.models.resnet50(weights=None, replace_stride_with_dilation=[False, True, True])
        self.body = nn.Sequential(r.conv1, r.bn1, r.relu, r.maxpool, r.layer1, r.layer2, r.layer3,
                                  r.layer4)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x)


class LORT(nn.Module):
    def __init__(self, trunk: str = "resnet50", input_hw=(240, 320), feat_dim: int = 128):
        super().__init__()
        self.trunk = DilatedResNet50() if trunk == "resnet50" else DilatedResNet18()
        trunk_hw = (math.ceil(input_hw[0] / 8), math.ceil(input_hw[1] / 8))
        self.psp = PSPHead(self.trunk.out_channels, trunk_hw)
        self.proj = nn.Conv2d(512, feat_dim, 1)
        self.score = CosineScore(feat_dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.score(self.proj(self.psp(self.trunk(x))))


def check_adaptive_pool(in_hw=(30, 40), bins=(1, 2, 3, 6)) -> None:
    g = torch.Generator().manual_seed(1)
    x = torch.randn(2, 5, *in_hw, generator=g)
    for b in bins:
        want = nn.AdaptiveAvgPool2d(b)(x)
        got = FixedAdaptiveAvgPool2d(in_hw, b)(x)
        err = (want - got).abs().max().item()
        if err > 1e-5:
            raise AssertionError(f"fixed pooling for bin {b} at {in_hw} differs from "
                                 f"AdaptiveAvgPool2d by {err}")


if __name__ == "__main__":
    check_adaptive_pool()
    for b in (1, 2, 3, 6):
        m = FixedAdaptiveAvgPool2d((30, 40), b)
        print(b, "AvgPool" if m.pool is not None else "MatMul", m.pool)
    print("fixed pooling matches nn.AdaptiveAvgPool2d")
