"""Independent Monte Carlo check of the Sonine brackets used by make_reference.py (optional, ~8 min).

The Galerkin matrix of the linearized Enskog collision operator is sampled directly on the basis
``S_{5/2}^(p)(C_i^2) (C_i C_i - C_i^2 I/3)``, ``C_i = sqrt(m_i/2T) c_i``.  The sampling uses pairs drawn from
Maxwellians, the hard-sphere rate ``pi sigma_kl^2 g`` and isotropic scattering, weighted by
``x_k x_l chi_kl``.  The right-hand side is ``x_i K'_i delta_p0``.  Neither the Tompson-Tipton-Loyalka weights
nor the omega integrals enter.  The ratios ``eta'_N/eta'_1`` (N = 2, 3) do not depend on the basis normalization,
and they are compared with the exact evaluation.  eta' is eta without its order-independent instantaneous part.

    /tmp/kingas-venv/bin/python benchmarks/exact_enskog/mc_bracket_check.py [--samples 2000000] [--seeds 4]
"""

import argparse
import math
import sys
from fractions import Fraction as Fr
from pathlib import Path

import mpmath as mp
import numpy as np
from scipy.special import eval_genlaguerre

sys.path.insert(0, str(Path(__file__).resolve().parent))
import make_reference as ref  # noqa: E402


def mc_ratios(x1, mr, dr, chi, K, nmax, samples, seed, chunk=250_000):
    rng = np.random.default_rng(seed)
    m, s, x = np.array([mr, 1.0]), np.array([dr, 1.0]), np.array([x1, 1 - x1])
    nb = 2 * nmax
    A = np.zeros((nb, nb))

    def phi(c, mi, p):
        C = np.sqrt(mi / 2) * c
        C2 = (C * C).sum(1)
        return eval_genlaguerre(p, 2.5, C2)[:, None, None] * (
            C[:, :, None] * C[:, None, :] - C2[:, None, None] * np.eye(3) / 3
        )

    for k in range(2):
        for l in range(2):
            mk, ml = m[k], m[l]
            acc = np.zeros((nb, nb))
            for _ in range(samples // chunk):
                ck = rng.normal(size=(chunk, 3)) / np.sqrt(mk)
                cl = rng.normal(size=(chunk, 3)) / np.sqrt(ml)
                g = np.linalg.norm(ck - cl, axis=1)
                w = rng.normal(size=(chunk, 3))
                w *= (g / np.linalg.norm(w, axis=1))[:, None]  # g' = |g| * isotropic direction
                V = (mk * ck + ml * cl) / (mk + ml)
                ckp, clp = V + ml / (mk + ml) * w, V - mk / (mk + ml) * w
                D = np.zeros((nb, chunk, 3, 3))
                for i in range(2):
                    for p in range(nmax):
                        if i == k:
                            D[i * nmax + p] += phi(ck, m[i], p) - phi(ckp, m[i], p)
                        if i == l:
                            D[i * nmax + p] += phi(cl, m[i], p) - phi(clp, m[i], p)
                Df = (D * np.sqrt(g)[None, :, None, None]).reshape(nb, -1)
                acc += Df @ Df.T
            A += x[k] * x[l] * chi[k][l] * math.pi * (0.5 * (s[k] + s[l])) ** 2 * acc
    rhs = np.zeros(nb)
    rhs[0], rhs[nmax] = x[0] * K[0], x[1] * K[1]
    vals = []
    for N in range(1, nmax + 1):
        idx = [i * nmax + p for i in range(2) for p in range(N)]
        vals.append(rhs[idx] @ np.linalg.solve(A[np.ix_(idx, idx)], rhs[idx]))
    return [v / vals[0] for v in vals]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=2_000_000)
    ap.add_argument("--seeds", type=int, default=4)
    args = ap.parse_args()
    mp.mp.dps = 30
    cases = [
        ("A dilute", Fr(1, 2), Fr(4), Fr(2), Fr(1, 10**12)),
        ("B dilute", Fr(1, 2), Fr(10), Fr(1, 2), Fr(1, 10**12)),
        ("C", Fr(3, 10), Fr(2), Fr(3, 2), Fr(3, 10)),
    ]
    for label, x1, mr, dr, phi in cases:
        chi = [[float(c) for c in row] for row in ref.gh_chi(x1, mr, dr, phi)]
        xf, sf = [float(x1), 1 - float(x1)], [float(dr), 1.0]
        n = float(phi) / (math.pi / 6 * sum(xf[i] * sf[i] ** 3 for i in range(2)))
        mm = [float(mr), 1.0]
        K = [
            1
            + 8
            * math.pi
            * n
            / 15
            * sum(xf[j] * mm[j] / (mm[i] + mm[j]) * ((sf[i] + sf[j]) / 2) ** 3 * chi[i][j] for j in range(2))
            for i in range(2)
        ]
        exact = []
        for N in (1, 2, 3):  # eta' = eta - eta'' (eta'' does not depend on N); recover it from N = 1
            exact.append(ref.ret_viscosity(x1, mr, dr, phi, N, chi)["eta"])
        bulk = _bulk_star(xf, mm, sf, n, chi)
        ex = [(e - bulk) / (exact[0] - bulk) - 1 for e in exact[1:]]
        runs = (
            np.array(
                [
                    mc_ratios(float(x1), float(mr), float(dr), chi, K, 3, args.samples, seed)[1:]
                    for seed in range(1, args.seeds + 1)
                ]
            )
            - 1
        )
        mean, sem = runs.mean(0), runs.std(0, ddof=1) / np.sqrt(len(runs))
        for N, e, mu_, se in zip((2, 3), ex, mean, sem):
            print(
                f"{label}: eta'_{N}/eta'_1 - 1  exact {e:.6f}  MC {mu_:.6f} +- {se:.6f}  ({(mu_ - e) / se:+.1f} sigma)"
            )
        sys.stdout.flush()


def _bulk_star(x, m, s, n, chi):
    def mu(i, j):
        return m[i] * m[j] / (m[i] + m[j])

    def sij(i, j):
        return (s[i] + s[j]) / 2

    bulk = (
        4
        * n**2
        * math.sqrt(2 * math.pi)
        / 15
        * sum(math.sqrt(mu(i, j)) * x[i] * x[j] * sij(i, j) ** 4 * chi[i][j] for i in range(2) for j in range(2))
    )
    return math.sqrt(math.pi) * sij(0, 1) ** 2 * math.sqrt(2 / mu(0, 1)) * bulk


if __name__ == "__main__":
    main()
