"""The SyNeT objective on a LORT-style embedding (SyNeT.tex, Methods, Eq. 1-5).

All features and centers are L2-normalised; similarities are cosines.
  L = L_LORT + lambda_neg * L_neg + lambda_rep * L_rep
  L_LORT = (1 - tau) L_OCC + tau L_CE + L_simclr
  L_OCC: positives toward the positive center (1 - cos).
  L_CE: cross-entropy over {positive center, K negative centers} with logits cos / tau:
        positives -> positive class, synthetic negatives -> the negative classes together,
        unlabeled -> their own sharpened prediction (LORT's soft assignment via prototypes;
        here the negative centers act as the prototypes).
  L_simclr: InfoNCE between the features of a crop and its mirror image (cells matched).
  L_neg = lambda_N L_neg^N + lambda_U L_neg^U (softmax over the K negative centers of the
        raw cosines, as in the paper): targets T are softmax responsibilities for synthetic
        negatives and Sinkhorn-balanced assignments for unlabeled features.
  L_rep = -1/K sum log(1 - <c_k, c_pos>) - gamma/(K(K-1)) sum_{i!=j} log(1 - <c_i, c_j>).
"""
from __future__ import annotations

import torch
import torch.nn.functional as F

TAU = 0.55
GAMMA = 0.1
LAMBDA_N = 0.5
LAMBDA_U = 0.5
LAMBDA_NEG = 1.0
LAMBDA_REP = 1.0
SINKHORN_EPS = 0.05
SINKHORN_ITERS = 3
SHARPEN = 2.0
U_TARGET = "balanced"  # "balanced": self-assigned soft targets; "none": unlabeled only in L_neg^U  # power applied to the unlabeled features' own prediction (LORT's soft target)


@torch.no_grad()
def sinkhorn(sim: torch.Tensor, eps: float = SINKHORN_EPS, iters: int = SINKHORN_ITERS) -> torch.Tensor:
    """Balanced soft assignment of N features to K centers (rows sum to 1, columns equal)."""
    q = torch.exp((sim - sim.max()) / eps).t()  # K x N
    q /= q.sum()
    k, n = q.shape
    for _ in range(iters):
        q /= q.sum(dim=1, keepdim=True)
        q /= k
        q /= q.sum(dim=0, keepdim=True)
        q /= n
    return (q * n).t()


def neg_center_loss(sim_neg: torch.Tensor, targets: torch.Tensor) -> torch.Tensor:
    """L_neg^(F): -1/|F| sum_i sum_k T_ik log softmax_k <f_i, c_k>."""
    if sim_neg.numel() == 0:
        return sim_neg.sum()
    return -(targets * F.log_softmax(sim_neg, dim=1)).sum(dim=1).mean()


def repulsion(c_pos: torch.Tensor, c_neg: torch.Tensor, gamma: float = GAMMA) -> torch.Tensor:
    k = c_neg.shape[0]
    eps = 1e-4  # keeps log finite if two centers meet
    pos_term = -torch.log(1 - c_neg @ c_pos + eps).mean()
    nn_ = c_neg @ c_neg.t()
    off = ~torch.eye(k, dtype=torch.bool)
    neg_term = -torch.log(1 - nn_[off] + eps).sum() / (k * (k - 1))
    return pos_term + gamma * neg_term


def info_nce(fa: torch.Tensor, fb: torch.Tensor, tau: float = TAU, cells: int = 128,
             gen: torch.Generator | None = None) -> torch.Tensor:
    """fa, fb: [B, D, H, W] features of a crop and of its mirror (already flipped back)."""
    b, d, h, w = fa.shape
    a = fa.permute(0, 2, 3, 1).reshape(b, h * w, d)
    p = fb.permute(0, 2, 3, 1).reshape(b, h * w, d)
    idx = torch.randperm(h * w, generator=gen)[:cells]
    a, p = a[:, idx], p[:, idx]
    logits = torch.einsum("bnd,bmd->bnm", a, p) / tau
    target = torch.arange(a.shape[1]).expand(b, -1)
    return F.cross_entropy(logits.reshape(-1, a.shape[1]), target.reshape(-1))


def synet_loss(f: torch.Tensor, f_mirror: torch.Tensor, labels: torch.Tensor, c_pos: torch.Tensor,
               c_neg: torch.Tensor, gen: torch.Generator | None = None) -> tuple[torch.Tensor, dict]:
    """f, f_mirror: [B, D, H, W] L2-normalised; labels [B, H, W]: 1 pos, 2 synthetic neg, 0 unlabeled,
    -1 ignore. c_pos [D], c_neg [K, D] (normalised here)."""
    c_pos = F.normalize(c_pos, dim=0)
    c_neg = F.normalize(c_neg, dim=1)
    d = f.shape[1]
    flat = f.permute(0, 2, 3, 1).reshape(-1, d)
    lab = labels.reshape(-1)
    sim_pos = flat @ c_pos                      # [N]
    sim_neg = flat @ c_neg.t()                  # [N, K]
    logits = torch.cat([sim_pos[:, None], sim_neg], dim=1) / TAU
    logp = F.log_softmax(logits, dim=1)
    P, Nn, U = lab == 1, lab == 2, lab == 0

    l_occ = (1 - sim_pos[P]).mean()
    ce_terms = [-logp[P, 0].mean()]
    if Nn.any():
        ce_terms.append(-torch.logsumexp(logp[Nn, 1:], dim=1).mean())
    if U_TARGET == "balanced":
        with torch.no_grad():
            # Pseudo-target: the prediction with the positive logit lifted by log K, so that
            # "positive" and "one of K negatives" start even (no 1:K prior), then sharpened.
            adj = logits[U].clone()
            adj[:, 0] += torch.log(torch.tensor(float(c_neg.shape[0])))
            q = F.softmax(adj, dim=1) ** SHARPEN
            q /= q.sum(dim=1, keepdim=True)
        ce_terms.append(-(q * logp[U]).sum(dim=1).mean())
    l_ce = sum(ce_terms) / len(ce_terms)
    l_simclr = info_nce(f, f_mirror, gen=gen)
    l_lort = (1 - TAU) * l_occ + TAU * l_ce + l_simclr

    # Negative-center assignment.
    with torch.no_grad():
        t_n = F.softmax(sim_neg[Nn] / TAU, dim=1)
        t_u = sinkhorn(sim_neg[U])
    l_neg_n = neg_center_loss(sim_neg[Nn], t_n)
    l_neg_u = neg_center_loss(sim_neg[U], t_u)
    l_neg = LAMBDA_N * l_neg_n + LAMBDA_U * l_neg_u
    l_rep = repulsion(c_pos, c_neg)
    total = l_lort + LAMBDA_NEG * l_neg + LAMBDA_REP * l_rep
    parts = {"occ": l_occ.item(), "ce": l_ce.item(), "simclr": l_simclr.item(), "neg": l_neg.item(),
             "rep": l_rep.item()}
    return total, parts
