"""Exact (revised) Enskog shear viscosities of elastic binary mixtures of hard disks (d = 2), order by order.

Writes ``tests/data/enskog_reference_d2.json``, the d = 2 counterpart of ``enskog_reference.json``: eta*,
eta_k*, eta_c* and the species' eta_k,i* of the mixtures A, B, C, D (D: two identical species) at Sonine
orders N = 1..NMAX, in kinmix's units (eta* = nu eta/(n T), nu = sqrt(pi) n sigma_12^(d-1) sqrt(2T/m_12)),
with kinmix's contact values chi_ij (jenkins-mancini, the default for disks).

Route (written for any d, independent of ``kinmix_plugins.sonine``)
---------------------------------------------------------------------
The classical Chapman-Cowling form of the revised Enskog theory, in the physical velocities:
``f_i^(1) = -f_i,M B_i(V) (V V)_T : grad u`` with ``B_i = sum_{p<N} b_ip S_p(m_i V^2/2T)``,
``S_p = L_p^(d/2+1)`` (``scipy.special.eval_genlaguerre``), and the equation

    f_i,M (m_i/T) K_i (V V)_T = -sum_j chi_ij sigma_ij^(d-1) int dV_j dsigma Theta(sigma.g) (sigma.g)
                                 f_i,M f_j,M [Phi_i' + Phi_j' - Phi_i - Phi_j],

projected on ``S_q(m_i V^2/2T) (V V)_T``.  ``K_i = 1 + 2 pi^(d/2)/((d+2) Gamma(d/2+1)) n sum_j x_j M_ji
sigma_ij^d chi_ij`` is the collisional-transfer factor (d = 3: 1 + (8 pi n/15) sum_j x_j M_ji sigma_ij^3 chi_ij,
pykingas' K'_i); the source has no component on S_q, q >= 1.  The kinetic viscosity is
``eta_k,i = n_i T^2 b_i0/m_i``, the collisional one ``eta_c = sum_i (K_i - 1) eta_k,i + eta''`` with
``eta'' = 2 sqrt(2) pi^((d-1)/2)/(d (d+2) Gamma(d/2)) sum_ij n_i n_j sigma_ij^(d+1) chi_ij sqrt(mu_ij T)``
(d = 3: pykingas' 4 n^2 sqrt(2 pi kT)/15 sum_ij sqrt(mu_ij) x_i x_j sigma_ij^4 chi_ij).

The collision integrals are done in the centre-of-mass variables ``V_i = G + M_j g``, ``V_j = G - M_i g``,
``g' = g - 2 (sigma.g) sigma``: the integrand depends on ``sigma`` through ``sigma sigma`` only, so
``int dsigma Theta(sigma.g)(sigma.g) F = (1/2) int dsigma |sigma.g| F``, and, being a rotation invariant,
it is the sphere's area times its value at ``sigma = e_d``.  There ``G`` and ``g_perp`` are Gaussian
(Gauss-Hermite) and ``|g_d| exp(-g_d^2)`` on the line is Gauss-Laguerre in ``g_d^2`` at ``+-sqrt(y)``: a
tensor-product rule exact for these polynomial integrands (degree <= 4N in each variable), in double
precision.  ``--check-d3`` runs the same code at d = 3 against ``enskog_reference.json`` (pykingas'
brackets in exact rational arithmetic).

How to run (kinmix's own venv; ~1 min, the d = 3 check a few more)::

    python benchmarks/exact_enskog/make_reference_d2.py [--nmax 8] [--check-d3 4]
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.special import eval_genlaguerre

REPO = Path(__file__).resolve().parents[2]
MIXTURES = [  # name, x1, m1/m2, sigma1/sigma2, phi: the mixtures of enskog_reference.json
    ("A", 0.5, 4.0, 2.0, 0.1),
    ("B", 0.5, 10.0, 0.5, 0.2),
    ("C", 0.3, 2.0, 1.5, 0.3),
    ("D", 0.5, 1.0, 1.0, 0.2),  # single-species limit: species 1 = species 2
]
#: converged dilute Sonine factor eta/eta_[1] of hard disks (Gass, J. Chem. Phys. 54, 1898 (1971), 3 digits)
F_INF_DISKS = 1.022
CHUNK = 1 << 16


def sonine(p: int, u, d: int):
    """``S_p(u) = L_p^(d/2+1)(u)``."""
    return eval_genlaguerre(p, d / 2 + 1, u)


def traceless_contraction(a, b, d):
    """``(a a)_T : (b b)_T = (a.b)^2 - a^2 b^2/d`` for arrays of vectors along the last axis."""
    return np.einsum("...k,...k->...", a, b) ** 2 - np.sum(a * a, -1) * np.sum(b * b, -1) / d


def rule(d: int, n: int):
    """Nodes ``(X, Y)`` (shape ``(P, d)`` each) and weights for ``int dX dY exp(-X^2 - Y^2) |Y_d| F``."""
    h, wh = np.polynomial.hermite.hermgauss(n)
    y, wl = np.polynomial.laguerre.laggauss(n)
    # int |u| e^{-u^2} F(u) du = (1/2) int e^{-y} [F(sqrt y) + F(-sqrt y)] dy
    u = np.concatenate([np.sqrt(y), -np.sqrt(y)])
    wu = np.concatenate([wl, wl]) / 2
    axes = [h] * (2 * d - 1) + [u]
    weights = [wh] * (2 * d - 1) + [wu]
    grids = np.meshgrid(*axes, indexing="ij")
    w = np.ones_like(grids[0])
    for k, wk in enumerate(weights):
        shape = [1] * len(axes)
        shape[k] = -1
        w = w * wk.reshape(shape)
    nodes = np.stack([g.ravel() for g in grids], axis=1)
    return w.ravel(), nodes[:, :d], nodes[:, d:]


def pair_integrals(m_i, m_j, order, d):
    """``(self, cross)``: ``int W psi_q(V_i) : [psi_p^i(V_i') - psi_p^i(V_i)]`` and the same with
    ``psi_p^j(V_j') - psi_p^j(V_j)``, where ``int W`` is ``int dV_i dV_j f_i,M f_j,M int dsigma
    Theta(sigma.g)(sigma.g)`` over ``n_i n_j``, at ``T = 1``; ``psi_p^k(V) = S_p(m_k V^2/2) (V V)_T``."""
    M, mu = m_i + m_j, m_i * m_j / (m_i + m_j)
    w, X, Y = rule(d, 2 * order + 1)
    area = 2 * math.pi ** (d / 2) / math.gamma(d / 2)
    # f_i f_j dV_i dV_j = n_i n_j (m_i m_j)^(d/2) (2 pi)^-d exp(-(M G^2 + mu g^2)/2) dG dg; G = sqrt(2/M) X,
    # g = sqrt(2/mu) Y: n_i n_j pi^-d exp(-X^2 - Y^2) dX dY; |sigma.g| = sqrt(2/mu) |Y_d|; the 1/2 of |.|
    pref = math.pi ** (-d) * area * math.sqrt(2 / mu) / 2
    self_ = np.zeros((order, order))
    cross = np.zeros((order, order))
    for start in range(0, w.size, CHUNK):
        sl = slice(start, start + CHUNK)
        G, g, wk = math.sqrt(2 / M) * X[sl], math.sqrt(2 / mu) * Y[sl], w[sl] * pref
        gp = g.copy()
        gp[:, -1] = -gp[:, -1]  # g' = g - 2 (e_d . g) e_d
        Vi, Vj = G + (m_j / M) * g, G - (m_i / M) * g
        Vip, Vjp = G + (m_j / M) * gp, G - (m_i / M) * gp
        Si = np.array([sonine(q, m_i * np.sum(Vi * Vi, 1) / 2, d) for q in range(order)])
        Sip = np.array([sonine(p, m_i * np.sum(Vip * Vip, 1) / 2, d) for p in range(order)])
        Sj = np.array([sonine(p, m_j * np.sum(Vj * Vj, 1) / 2, d) for p in range(order)])
        Sjp = np.array([sonine(p, m_j * np.sum(Vjp * Vjp, 1) / 2, d) for p in range(order)])
        for other, other_p, S, Sp, out in ((Vi, Vip, Si, Sip, self_), (Vj, Vjp, Sj, Sjp, cross)):
            after = wk * traceless_contraction(Vi, other_p, d)
            before = wk * traceless_contraction(Vi, other, d)
            out += (Si * after) @ Sp.T - (Si * before) @ S.T
    return self_, cross


def ret_viscosity(x1, mr, dr, phi, order, d, chi, integrals=None):
    """Reduced eta*, eta_k*, eta_c*, eta_k,i* of the binary at Sonine order ``order`` (T = 1, m2 = sigma2 = 1)."""
    x = np.array([x1, 1 - x1])
    m = np.array([mr, 1.0])
    sig = np.array([dr, 1.0])
    chi = np.asarray(chi, float)
    vol = math.pi ** (d / 2) / (2**d * math.gamma(d / 2 + 1))  # volume of a d-ball of diameter 1
    n = phi / (vol * np.sum(x * sig**d))
    ni = n * x
    sij = (sig[:, None] + sig[None, :]) / 2
    mu = m[:, None] * m[None, :] / (m[:, None] + m[None, :])
    A = np.zeros((2 * order, 2 * order))
    for i in range(2):
        for j in range(2):
            self_, cross = integrals[(i, j)] if integrals else pair_integrals(m[i], m[j], order, d)
            c = chi[i, j] * sij[i, j] ** (d - 1) * ni[i] * ni[j]
            A[i * order : (i + 1) * order, i * order : (i + 1) * order] += c * self_[:order, :order]
            A[i * order : (i + 1) * order, j * order : (j + 1) * order] += c * cross[:order, :order]
    # K_i: the collisional transfer in the source; M_ji = m_j/(m_i + m_j)
    Mji = m[None, :] / (m[:, None] + m[None, :])
    K = 1 + 2 * math.pi ** (d / 2) / ((d + 2) * math.gamma(d / 2 + 1)) * n * np.sum(x * Mji * sij**d * chi, axis=1)
    L = np.zeros(2 * order)
    for i in range(2):
        L[i * order] = K[i] * m[i] * ni[i] / m[i] ** 2 * (d - 1) * (d + 2)  # (m_i/T) K_i int f_M (VV)_T:(VV)_T
    b = np.linalg.solve(-A, L)
    eta_k_i = ni * b[::order] / m  # n_i T^2 b_i0/m_i
    bulk = (
        2 * math.sqrt(2) * math.pi ** ((d - 1) / 2) / (d * (d + 2) * math.gamma(d / 2))
        * np.sum(ni[:, None] * ni[None, :] * sij ** (d + 1) * chi * np.sqrt(mu))
    )  # fmt: skip
    eta_c = float(np.sum((K - 1) * eta_k_i) + bulk)
    to_star = math.sqrt(math.pi) * sij[0, 1] ** (d - 1) * math.sqrt(2 / mu[0, 1])  # nu/(n T) at T = 1
    return {
        "eta": to_star * (float(eta_k_i.sum()) + eta_c),
        "eta_k": to_star * float(eta_k_i.sum()),
        "eta_c": to_star * eta_c,
        "eta_k_species": [to_star * float(e) for e in eta_k_i],
    }


def orders_table(x1, mr, dr, phi, nmax, d, chi):
    """eta at N = 1..nmax; the integrals made once at nmax (the basis is nested)."""
    m = [mr, 1.0]
    integrals = {(i, j): pair_integrals(m[i], m[j], nmax, d) for i in range(2) for j in range(2)}
    return {N: ret_viscosity(x1, mr, dr, phi, N, d, chi, integrals) for N in range(1, nmax + 1)}


def kinmix_values(cases, d, chi_name):
    """chi_ij and GDH at alpha = 1 from kinmix (its own process, as the d = 3 script does)."""
    code = (
        "import json, sys\n"
        "from kinmix import Mixture, registry, evaluate\n"
        "d, chi = int(sys.argv[2]), sys.argv[3]\n"
        "out = []\n"
        "for x1, mr, dr, phi in json.loads(sys.argv[1]):\n"
        "    mix = Mixture.from_ratios(x1=x1, mass_ratio=mr, diameter_ratio=dr, phi=phi, alpha=1.0, dim=d)\n"
        "    r = evaluate(mix, theories=['gdh'], chi=chi)[0]\n"
        "    out.append({'chi': registry.get('chi', chi).chi(mix).tolist(),\n"
        "                'gdh': {k: float(getattr(r, k)) for k in ('eta', 'eta_k', 'eta_c')}})\n"
        "print(json.dumps(out))\n"
    )
    res = subprocess.run(
        [sys.executable, "-c", code, json.dumps(cases), str(d), chi_name],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(res.stdout)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nmax", type=int, default=8, help="highest Sonine order (default 8)")
    ap.add_argument("--out", default=str(REPO / "tests" / "data" / "enskog_reference_d2.json"))
    ap.add_argument("--check-d3", type=int, default=0, metavar="N", help="also check d = 3 up to order N")
    args = ap.parse_args(argv)
    d, chi_name = 2, "jenkins-mancini"
    checks = {}
    if args.check_d3:
        ref = json.loads((REPO / "tests" / "data" / "enskog_reference.json").read_text())
        worst = 0.0
        for entry in ref["mixtures"]:
            table = orders_table(
                entry["x1"], entry["mass_ratio"], entry["diameter_ratio"], entry["phi"], args.check_d3, 3, entry["chi"]
            )
            for N, r in table.items():
                exact = entry["orders"][str(N)]
                for q in ("eta", "eta_k", "eta_c"):
                    worst = max(worst, abs(r[q] / exact[q] - 1))
                for a, b in zip(r["eta_k_species"], exact["eta_k_species"]):
                    worst = max(worst, abs(a / b - 1))
        checks["d3_max_rel_diff_vs_enskog_reference_json"] = worst
        checks["d3_orders_checked"] = args.check_d3
        print(f"d = 3 against enskog_reference.json, N <= {args.check_d3}: max rel diff {worst:.2e}", file=sys.stderr)

    km = kinmix_values([list(c[1:]) for c in MIXTURES], d, chi_name)
    mixtures = []
    for (name, x1, mr, dr, phi), kv in zip(MIXTURES, km):
        table = orders_table(x1, mr, dr, phi, args.nmax, d, kv["chi"])
        inc = [abs(table[N]["eta"] - table[N - 1]["eta"]) for N in range(2, args.nmax + 1)]
        top = table[args.nmax]
        entry = {
            "name": name,
            "x1": x1,
            "mass_ratio": mr,
            "diameter_ratio": dr,
            "phi": phi,
            "alpha": 1.0,
            "dim": d,
            "chi": kv["chi"],
            "orders": {str(N): r for N, r in table.items()},
            "sonine_order": args.nmax,
            "eta": top["eta"],
            "eta_k": top["eta_k"],
            "eta_c": top["eta_c"],
            "eta_k_species": top["eta_k_species"],
            "truncation_error": inc[-1],
            "truncation_error_conservative": max(inc[-3:]),
            "checks": {
                "gdh_first_sonine_kinmix": kv["gdh"],
                "N1_rel_diff_gdh": {q: table[1][q] / kv["gdh"][q] - 1 for q in ("eta", "eta_k", "eta_c")},
                "eta_monotone_in_N": all(table[N]["eta"] >= table[N - 1]["eta"] for N in range(2, args.nmax + 1)),
            },
        }
        mixtures.append(entry)
        print(f"{name}: " + "  ".join(f"N={N}:{r['eta']:.9f}" for N, r in table.items()), file=sys.stderr)

    dilute = orders_table(0.5, 1.0, 1.0, 1e-12, args.nmax, d, [[1.0, 1.0], [1.0, 1.0]])
    f = {str(N): r["eta"] / dilute[1]["eta"] for N, r in dilute.items()}
    out = {
        "source": (
            "revised Enskog theory of hard disks (Chapman-Cowling brackets in the centre-of-mass variables, "
            "the collisional transfer K_i and eta'' written for any d), integrated by a tensor-product "
            "Gauss-Hermite/Gauss-Laguerre rule exact for the polynomial integrands, in double precision, by "
            "benchmarks/exact_enskog/make_reference_d2.py; the same code at d = 3 reproduces "
            "enskog_reference.json (checks)"
        ),
        "chi": f"{chi_name} (kinmix values)",
        "definitions": {
            "eta": "nu eta/(n T), nu = sqrt(pi) n sigma_12^(d-1) sqrt(2T/m_12), m_12 = m1 m2/(m1+m2)",
            "eta_k": "kinetic part n_i T^2 b_i0/m_i summed",
            "eta_c": "eta - eta_k: collisional transfer (K_i - 1) eta_k,i + instantaneous (eta'') part",
            "orders": "N = number of Sonine terms per species (N = 1: first Sonine = kinmix GDH at alpha = 1)",
        },
        "checks": {
            **checks,
            "dilute_disk_sonine_factor_f_N": f,
            "dilute_f_inf_gass_1971": F_INF_DISKS,
        },
        "mixtures": mixtures,
    }
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
