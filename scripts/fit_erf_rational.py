#!/usr/bin/python3
"""Fits vec_math.h's verf_rational: erf(x) ~ x P(x^2) / Q(x^2) on [0, 3.92].

Debian's system interpreter has what this needs (python3-numpy, -scipy,
-mpmath). Two steps:
 1. In double: nonlinear least squares of the rational against mpmath's erf
    on Chebyshev nodes, reweighted towards the largest errors (Lawson) until
    the fit is near-minimax (1.6e-8 for degrees 5 / 5).
 2. In float: the coefficients rounded to float32, then moved one at a time
    by a few ulps while that lowers the maximum error of the float evaluation
    (Horner with FMA, as the vector code runs it) on a dense grid, keeping
    r(3.92) >= 1 so the clamp gives erf = +-1 exactly past it.
Prints the coefficients in the order vec_math.h lists them (highest first).
"""
import mpmath as mp
import numpy as np
from scipy.optimize import least_squares
from scipy.special import erf

N_P, N_Q, CLAMP = 5, 5, np.float32(3.92)


def fit_double():
    mp.mp.dps = 30
    nodes = 3000
    x = np.array([float(CLAMP) / 2 * (1 - np.cos(np.pi * (i + 0.5) / nodes)) for i in range(nodes)])
    f = np.array([float(mp.erf(v)) for v in x])
    t = (x / float(CLAMP)) ** 2  # scaled so the columns are well conditioned

    def rat(s):
        p, q = s[:N_P + 1], np.concatenate([[1.0], s[N_P + 1:]])
        return x * np.polyval(p[::-1], t) / np.polyval(q[::-1], t)

    a = np.hstack([np.stack([x * t ** j for j in range(N_P + 1)], 1),
                   np.stack([-f * t ** j for j in range(1, N_Q + 1)], 1)])
    s = np.linalg.lstsq(a, f, rcond=None)[0]
    w = np.ones(nodes) / nodes
    for _ in range(40):
        s = least_squares(lambda v: np.sqrt(w) * (rat(v) - f), s, xtol=1e-15, ftol=1e-15, gtol=1e-15,
                          method="lm").x
        err = rat(s) - f
        w = np.maximum(w * np.abs(err) ** 0.7 / np.sum(w * np.abs(err) ** 0.7), 1e-9)
    print("double fit: max |error| %.3g" % np.abs(err).max())
    c2 = float(CLAMP) ** 2
    p = [s[j] / c2 ** j for j in range(N_P + 1)]
    q = [1.0] + [s[N_P + j] / c2 ** j for j in range(1, N_Q + 1)]
    return np.array(p + q, dtype=np.float32)


def eval_float(x, pq):
    p, q = pq[:N_P + 1], pq[N_P + 1:]
    fma = lambda a, b, c: (a.astype(np.float64) * b + np.float64(c)).astype(np.float32)
    t = np.minimum(CLAMP, np.maximum(-CLAMP, x)).astype(np.float32)
    u = (t * t).astype(np.float32)
    pv, qv = np.full_like(u, p[N_P]), np.full_like(u, q[N_Q])
    for j in range(N_P - 1, -1, -1):
        pv = fma(pv, u, p[j])
    for j in range(N_Q - 1, -1, -1):
        qv = fma(qv, u, q[j])
    y = ((t * pv).astype(np.float32) / qv).astype(np.float32)
    return np.minimum(np.float32(1), np.maximum(np.float32(-1), y))


def tune_float(pq):
    grid = np.concatenate([np.linspace(0, float(CLAMP), 400001),
                           np.random.RandomState(1).uniform(0, float(CLAMP), 200000)]).astype(np.float32)
    want = erf(grid.astype(np.float64))

    def cost(v):
        ends_at_one = eval_float(np.array([CLAMP], np.float32), v)[0] >= 1
        return np.abs(eval_float(grid, v) - want).max() + (0 if ends_at_one else 1)

    best = cost(pq)
    for _ in range(6):
        improved = False
        for i in range(len(pq)):
            if i == N_P + 1:
                continue  # Q(0) = 1
            for step in (-64, -16, -8, -4, -2, -1, 1, 2, 4, 8, 16, 64):
                trial = pq.copy()
                trial[i:i + 1] = (trial[i:i + 1].view(np.int32) + step).view(np.float32)
                c = cost(trial)
                if c < best:
                    best, pq, improved = c, trial, True
        if not improved:
            break
    print("float evaluation: max |error| %.3g" % best)
    return pq


def main():
    pq = tune_float(fit_double())
    print("P (highest first):", ", ".join("%.9e" % v for v in pq[N_P::-1]))
    print("Q (highest first):", ", ".join("%.9e" % v for v in pq[:N_P:-1]))


if __name__ == "__main__":
    main()
