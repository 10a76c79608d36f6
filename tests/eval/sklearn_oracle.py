#!/usr/bin/env python3
"""Checks SyNeT-RT's AUROC, AP and MaxF against scikit-learn (an independent
implementation) on random score sets: continuous scores, heavily tied scores,
and unbalanced labels. Scores are drawn on the 8192-bin grid of [-1, 1] (bin
lower edges) so that binning does not change the answer; the bars are then
float-rounding tight (1e-6).
usage: sklearn_oracle.py METRICS_FROM_TEXT
"""
import subprocess
import sys

import numpy as np
from sklearn.metrics import average_precision_score, precision_recall_curve, roc_auc_score


def ours(tool, scores, labels):
    text = ''.join('%.9g %d\n' % (s, l) for s, l in zip(scores, labels))
    out = subprocess.run([tool], input=text, capture_output=True, text=True, check=True).stdout
    return {k: float(v) for k, v in (line.split() for line in out.splitlines())}


def main():
    tool = sys.argv[1]
    rng = np.random.default_rng(5)
    grid = -1.0 + 2.0 * np.arange(8192) / 8192  # bin lower edges
    cases = []
    for n, p_pos, spread in ((2000, 0.5, 8192), (5000, 0.1, 8192), (3000, 0.7, 40), (500, 0.3, 3)):
        labels = (rng.random(n) < p_pos).astype(int)
        centre = rng.integers(0, 8192 - spread + 1)
        idx = centre + rng.integers(0, spread, n) + labels * (spread // 5)  # positives score higher
        idx = np.clip(idx, 0, 8191)
        cases.append((grid[idx].astype(np.float32), labels))
    failures = 0
    for k, (scores, labels) in enumerate(cases):
        m = ours(tool, scores, labels)
        auroc = roc_auc_score(labels, scores)
        ap = average_precision_score(labels, scores)
        prec, rec, _ = precision_recall_curve(labels, scores)
        f = np.where(prec + rec > 0, 2 * prec * rec / np.maximum(prec + rec, 1e-300), 0)
        maxf = f.max()
        for name, want in (('auroc', auroc), ('ap', ap), ('maxf', maxf)):
            ok = abs(m[name] - want) <= 1e-6
            print('case %d %-5s ours %.9f sklearn %.9f %s' % (k, name, m[name], want, 'ok' if ok else 'MISMATCH'))
            failures += not ok
    if failures:
        sys.exit('%d mismatches against sklearn' % failures)


if __name__ == '__main__':
    main()
