"""Exact (revised) Enskog shear viscosities of elastic binary hard-sphere mixtures, d = 3.

Writes ``tests/data/enskog_reference.json``: eta*, eta_k*, eta_c* at Sonine orders N = 1..NMAX for the
benchmark mixtures A, B, C and D (D: the single-species limit, two identical species), in kinmix's units
(eta* = nu eta / (n T), nu = sqrt(pi) n sigma_12^2 sqrt(2T/m_12)), with kinmix's Grundke-Henderson contact
values chi_ij.

Method
------
The equations are those of pykingas 2.0.0 (revised Enskog theory, ``pykingas.HardSphere``):
``eta = eta' + eta''``, ``eta' = (kT/2) sum_i K'_i x_i b_i`` with ``V b = beta`` (``get_viscosity_matrix``,
``get_viscosity_vector``), ``K'_i = 1 + (8 pi n/15) sum_j x_j M_ji sigma_ij^3 chi_ij`` and
``eta'' = (4 n^2 sqrt(2 pi kT)/15) sum_ij sqrt(m_ij) x_i x_j sigma_ij^4 chi_ij``.  The kinetic part is
``eta_k = (kT/2) sum_i x_i b_i`` and ``eta_c = eta - eta_k`` (collisional transfer + instantaneous part),
the split kinmix's GDH uses.

pykingas's own double-precision numbers are wrong for N >= 6: ``HardSphere::w_integral`` keeps (r+1)! in a
C ``int``, which overflows for r >= 12 (first needed at N = 6).  Its C++ rdf cannot be replaced from
Python either.  So this script evaluates the same equations in exact arithmetic: the Tompson-Tipton-Loyalka
weights ``B'``/``B''`` and the hard-sphere ``W(l, r)`` are copied verbatim from pykingas v2.0.0
(cpp/KineticGas.cpp, cpp/HardSphere.h) into ``fractions.Fraction``.  The linear solve runs in mpmath
(40 digits), with chi_ij taken from kinmix.  pykingas itself is run too, at N <= 6: at N <= 5 it has to
agree with the exact evaluation to ~1e-12 once its k_B mismatch is corrected (see ``native_pykingas``).

How to run
----------
    python3.11 -m venv /tmp/kingas-venv
    /tmp/kingas-venv/bin/pip install pykingas==2.0.0 mpmath
    /tmp/kingas-venv/bin/python benchmarks/exact_enskog/make_reference.py          # ~1 min
        [--nmax 12] [--kinmix-python .venv/bin/python] [--out tests/data/enskog_reference.json]

kinmix (chi_ij and the GDH first-Sonine check) is called through ``--kinmix-python``, so pykingas's old
numpy never meets kinmix's environment.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from fractions import Fraction as Fr
from functools import lru_cache
from math import factorial as fac
from pathlib import Path

import mpmath as mp

REPO = Path(__file__).resolve().parents[2]
MIXTURES = [  # name, x1, m1/m2, sigma1/sigma2, phi (exact rationals)
    ("A", Fr(1, 2), Fr(4), Fr(2), Fr(1, 10)),
    ("B", Fr(1, 2), Fr(10), Fr(1, 2), Fr(1, 5)),
    ("C", Fr(3, 10), Fr(2), Fr(3, 2), Fr(3, 10)),
    ("D", Fr(1, 2), Fr(1), Fr(1), Fr(1, 5)),  # single-species limit: species 1 = species 2
]
F_INF = 1.016034  # converged dilute Sonine factor eta/eta_[1] (Pekeris-Alterman 1957)
REFERENCE_A_N4 = 0.8593  # known exact-Enskog value of mixture A at Sonine order 4
K_B_CPP = 1.38064852e-23  # BOLTZMANN in pykingas' cpp/global_params.h (CODATA 2014)


# ------------------------------------------------------------------ pykingas' bracket-integral weights, exact
def _poch(z, n):
    return Fr(fac(z + n - 1), fac(z - 1))


@lru_cache(maxsize=None)
def b_prime(p, q, r, l, M1, M2):
    """KineticGas::B_prime (the i = -1 term carries a factor (1 - delta(i, -1)) = 0 and is skipped)."""
    if r == p + q + 3:
        return Fr(0)
    G, F = (M1 - M2) / M2, (M1**2 + M2**2) / (2 * M1 * M2)
    val = Fr(0)
    for i in range(max(l - 2, 0), min(p, q, r, p + q + 2 - r) + 1):
        inner = Fr(0)
        for w in range(min(p, q, p + q + 2 - r) - i + 1):
            num = (
                _poch(p + 1 - i - w, w)
                * _poch(q + 1 - i - w, w)
                * _poch(p + q + 3 - i - r - w, w)
                * Fr(2) ** (2 * w - 2)
                * G**w
                * _poch(p + q + 4 - i - w, w)
                * (M1 * M2) ** i
                * M2 ** (p + q - 2 * i - w)
                * F ** (i + 2 - l)
                * M1**2
                * 4
            )
            den = (
                fac(w)
                * _poch(p + q + 1 - 2 * i - w, w)
                * _poch(2 * (p + q + 3 - i) - 2 * w + 1, w)
                * _poch(2 * (p + q + 3 - i) - w + 1, w)
                * fac(l)
                * fac(i + 2 - l)
            )
            inner += (
                num
                / den
                * (
                    Fr(3, 2) * (M2 / M1) ** 2 * l * (l - 1) * (r - i) * (r - i - 1)
                    - (2 / F) * (M2 / M1) * l * (i + 2 - l) * (r - i) * (p + q + 2 - i - r - w)
                    + (1 / F) ** 2
                    * (i + 1 - l)
                    * (i + 2 - l)
                    * (
                        (p + q + 1 - i - r - w) * (p + q + 2 - i - r - w)
                        - Fr(1, 2) * (M2 / M1) ** 2 * (r - i) * (r - i - 1)
                    )
                )
            )
        val += (
            Fr(
                4**r * 8**i * fac(p + q - 2 * i) * (-1) ** (r + i) * fac(r + 1) * fac(2 * (p + q + 3 - i)),
                4 ** (p + q + 2)
                * fac(p - i)
                * fac(q - i)
                * fac(r - i)
                * fac(p + q + 2 - i - r)
                * fac(2 * r + 2)
                * fac(p + q + 3 - i),
            )
            * inner
        )
    return val


@lru_cache(maxsize=None)
def b_dblprime(p, q, r, l, M1, M2):
    """KineticGas::B_dblprime."""
    if r == p + q + 3:
        return Fr(0)
    val = Fr(0)
    for i in range(max(l - 2, 0), min(p, q, r, p + q + 2 - r) + 1):
        pre = Fr(
            4**r * 8**i * fac(p + q - 2 * i) * (-1) ** (r + i + l) * fac(r + 1) * fac(2 * (p + q + 3 - i)),
            4 ** (p + q + 2)
            * fac(p - i)
            * fac(q - i)
            * fac(r - i)
            * fac(p + q + 2 - i - r)
            * fac(2 * r + 2)
            * fac(p + q + 3 - i)
            * fac(l)
            * fac(i + 2 - l),
        )
        val += pre * (
            (i + 1 - l) * (i + 2 - l) * ((p + q + 1 - i - r) * (p + q + 2 - i - r) - Fr(1, 2) * (r - i) * (r - i - 1))
            + Fr(3, 2) * (l - 1) * l * (r - i) * (r - i - 1)
            - 2 * l * (i + 2 - l) * (r - i) * (p + q + 2 - i - r)
        )
    return val * M2 ** (p + 1) * M1 ** (q + 1)


def w_hs(l, r):
    """HardSphere::w_integral, with (r+1)! exact (pykingas' int overflows for r >= 12)."""
    return (Fr(1, 4) * (2 - Fr(2, l + 1)) if l % 2 == 0 else Fr(1, 2)) * fac(r + 1)


@lru_cache(maxsize=None)
def l_weights(p, q, M1, M2):
    """(L_ij, L_i) of KineticGas.cpp divided by the pair factor of HardSphere::omega."""
    a = b = Fr(0)
    for l in range(1, min(p, q) + 3):
        for r in range(l, p + q + 5 - l):
            a += b_dblprime(p, q, r, l, M1, M2) * w_hs(l, r)
            b += b_prime(p, q, r, l, M1, M2) * w_hs(l, r)
    return Fr(16, 3) * a, Fr(16, 3) * b


# ------------------------------------------------------------------ the RET viscosity, kT = 1, m2 = sigma2 = 1
def _mpf(v):
    return mp.mpf(v.numerator) / v.denominator if isinstance(v, Fr) else mp.mpf(v)


def gh_chi(x1, mr, dr, phi):
    """Grundke-Henderson / BMCSL contact values, written as kinmix writes them (fallback, cross-check)."""
    x, s, phi = [_mpf(x1), 1 - _mpf(x1)], [_mpf(dr), mp.mpf(1)], _mpf(phi)
    M2, M3 = (sum(xi * si**k for xi, si in zip(x, s)) for k in (2, 3))
    a = 1 / (1 - phi)
    return [
        [
            a + X * (1.5 * phi * a * a + 0.5 * (phi * a) ** 2 * a * X)
            for X in (s[i] * s[j] * M2 / ((s[i] + s[j]) / 2 * M3) for j in range(2))
        ]
        for i in range(2)
    ]


def ret_viscosity(x1, mr, dr, phi, N, chi, friction=(0, 0)):
    """Reduced eta*, eta_k*, eta_c*, per-species eta_k* at Sonine order N (N terms, p = 0..N-1).

    ``friction``: the stochastic bath's ``gamma_i* = gamma_i/nu`` (at ``T_i = T_b = 1``, alpha = 1).  Its
    Fokker-Planck operator is diagonal in the Sonine basis: ``S_p^(5/2)(c^2) c_x c_y`` is an eigenfunction
    of eigenvalue ``2 (1 + p) gamma_i``, and in the standard normalisation of these brackets (V_11/V_00 =
    205/48 for one dilute species) the basis function's weight is ``(7/2)_p / p!`` times that of ``p = 0``,
    where the drag adds ``2 gamma_i x_i / n`` to ``V`` (``tau_ij = n V_ij / x_j``).
    """
    m, x = [mr, Fr(1)], [x1, 1 - x1]
    xm, sm = [_mpf(v) for v in x], [_mpf(dr), mp.mpf(1)]
    n = _mpf(phi) / (mp.pi / 6 * sum(xm[i] * sm[i] ** 3 for i in range(2)))
    chi = [[mp.mpf(c) for c in row] for row in chi]
    M = [[m[i] / (m[i] + m[j]) for j in range(2)] for i in range(2)]
    mu = [[_mpf(m[i] * m[j] / (m[i] + m[j])) for j in range(2)] for i in range(2)]
    sij = [[(sm[i] + sm[j]) / 2 for j in range(2)] for i in range(2)]
    omega_pref = [[sij[i][j] ** 2 / 2 * mp.sqrt(2 * mp.pi / mu[i][j]) for j in range(2)] for i in range(2)]
    V = mp.matrix(2 * N, 2 * N)
    for p in range(N):
        for q in range(N):
            for i in range(2):
                for j in range(2):
                    v = xm[i] * xm[j] * chi[i][j] * _mpf(l_weights(p, q, M[i][j], M[j][i])[0]) * omega_pref[i][j]
                    if i == j:
                        v += sum(
                            xm[i] * xm[k] * chi[i][k] * _mpf(l_weights(p, q, M[i][k], M[k][i])[1]) * omega_pref[i][k]
                            for k in range(2)
                        )
                    V[p * 2 + i, q * 2 + j] = 2 * v / 5
    nu = mp.sqrt(mp.pi) * n * sij[0][1] ** 2 * mp.sqrt(2 / mu[0][1])
    for p in range(N):
        weight = mp.rf(mp.mpf(7) / 2, p) / mp.factorial(p)
        for i in range(2):
            V[p * 2 + i, p * 2 + i] += 2 * (1 + p) * _mpf(friction[i]) * nu * xm[i] / n * weight
    K = [
        1 + 8 * mp.pi * n / 15 * sum(xm[j] * _mpf(M[j][i]) * sij[i][j] ** 3 * chi[i][j] for j in range(2))
        for i in range(2)
    ]
    b = mp.lu_solve(V, mp.matrix([2 * xm[i] * K[i] for i in range(2)] + [0] * (2 * N - 2)))
    eta_prime = sum(K[i] * xm[i] * b[i] / 2 for i in range(2))
    eta_bulk = (
        4
        * n**2
        * mp.sqrt(2 * mp.pi)
        / 15
        * sum(mp.sqrt(mu[i][j]) * xm[i] * xm[j] * sij[i][j] ** 4 * chi[i][j] for i in range(2) for j in range(2))
    )
    to_star = mp.sqrt(mp.pi) * sij[0][1] ** 2 * mp.sqrt(2 / mu[0][1])  # nu/(n T) at T = 1
    eta_k_i = [to_star * xm[i] * b[i] / 2 for i in range(2)]
    eta = to_star * (eta_prime + eta_bulk)
    return {
        "eta": float(eta),
        "eta_k": float(sum(eta_k_i)),
        "eta_c": float(eta - sum(eta_k_i)),
        "eta_k_species": [float(e) for e in eta_k_i],
    }


# ------------------------------------------------------------------ pykingas itself (SI units)
def native_pykingas(x1, mr, dr, phi, orders, single=False, T=300.0, M2=40.0, s2=3e-10):
    """pykingas.HardSphere.viscosity [Pa s] -> eta*; raw, and with its k_B mismatch removed.

    The C++ side uses k_B = 1.38064852e-23 (matrix, vector, omega), the Python side scipy's 1.380649e-23
    (the prefactor kT/2 of eta', eta'' and our conversion), so eta'* comes out too large by
    sqrt(k_py/k_cpp) = 1 + 1.7e-7; ``kB_fixed`` divides that out.  Also returns pykingas' rdf.
    """
    import numpy as np
    from pykingas.HardSphere import HardSphere
    from scipy.constants import Avogadro
    from scipy.constants import Boltzmann as kB

    x1, mr, dr, phi = float(x1), float(mr), float(dr), float(phi)
    s = np.array([dr * s2, s2])
    if single:
        hs, x = HardSphere("AR", mole_weights=[M2], sigma=[s2]), [0.5, 0.5]
    else:
        hs, x = HardSphere("AR,KR", mole_weights=[mr * M2, M2], sigma=list(s)), [x1, 1 - x1]
    n = phi / (math.pi / 6 * (x[0] * hs.sigma[0][0] ** 3 + x[1] * hs.sigma[1][1] ** 3))
    m, sig = hs.m, hs.sigma
    m12 = m[0] * m[1] / (m[0] + m[1])
    to_star = math.sqrt(math.pi) * n * sig[0][1] ** 2 * math.sqrt(2 * kB * T / m12) / (n * kB * T)
    chi = np.array(hs.cpp_kingas.get_rdf(n, T, x))
    bulk = (
        4
        * n**2
        * math.sqrt(2 * math.pi * kB * T)
        / 15
        * sum(
            math.sqrt(m[i] * m[j] / (m[i] + m[j])) * x[i] * x[j] * sig[i][j] ** 4 * chi[i][j]
            for i in range(2)
            for j in range(2)
        )
    )
    out = {}
    for N in orders:
        eta = hs.viscosity(T, Avogadro / n, x, N=N)
        out[N] = {"raw": eta * to_star, "kB_fixed": ((eta - bulk) * math.sqrt(K_B_CPP / kB) + bulk) * to_star}
    return out, chi.tolist()


def kinmix_values(python, cases):
    """chi_ij (grundke-henderson) and the GDH first-Sonine result from kinmix, in its own environment."""
    code = (
        "import json, sys\n"
        "from kinmix import Mixture, registry, evaluate\n"
        "out = []\n"
        "for x1, mr, dr, phi in json.loads(sys.argv[1]):\n"
        "    mix = Mixture.from_ratios(x1=x1, mass_ratio=mr, diameter_ratio=dr, phi=phi, alpha=1.0)\n"
        "    r = evaluate(mix, theories=['gdh'], chi='grundke-henderson')[0]\n"
        "    out.append({'chi': registry.get('chi', 'grundke-henderson').chi(mix).tolist(),\n"
        "                'gdh': {k: float(getattr(r, k)) for k in ('eta', 'eta_k', 'eta_c')}})\n"
        "print(json.dumps(out))\n"
    )
    arg = json.dumps([[float(v) for v in c] for c in cases])
    res = subprocess.run([python, "-c", code, arg], cwd=REPO, capture_output=True, text=True, check=True)
    return json.loads(res.stdout)


# ------------------------------------------------------------------ driver
def orders_table(x1, mr, dr, phi, nmax, chi):
    return {N: ret_viscosity(x1, mr, dr, phi, N, chi) for N in range(1, nmax + 1)}


def single_species_closed_form(phi, f):
    """Single-component Enskog (Chapman-Cowling 16.41, kinmix units) with the Carnahan-Starling chi.

    eta*   = (5/8) f (1 + 8 phi chi/5)^2/chi + 96 phi^2 chi/(5 pi)
    eta_k* = (5/8) f (1 + 8 phi chi/5)/chi          (b is proportional to K' = 1 + 8 phi chi/5)
    f = eta_dilute/eta_dilute[first Sonine]; the eta'' term (96/(5 pi)) is exact at every order.
    """
    phi = _mpf(phi)
    chi = (1 - phi / 2) / (1 - phi) ** 3
    k = 1 + 8 * phi * chi / 5
    eta_k = mp.mpf(5) / 8 * f * k / chi
    eta = eta_k * k + 96 * phi**2 * chi / (5 * mp.pi)
    return {"eta": float(eta), "eta_k": float(eta_k), "eta_c": float(eta - eta_k)}, float(chi)


def single_species_limit_checks(phi, table, chi, nmax):
    """Mixture D (two identical species) against the single-component closed form, order by order."""
    # dilute Sonine factors at phi = 0 exactly (chi = 1, n = 0): eta*_dilute(N = 1) = 5/8
    dil = orders_table(Fr(1, 2), Fr(1), Fr(1), Fr(0), nmax, [[1, 1], [1, 1]])
    f0 = {N: mp.mpf(r["eta"]) * 8 / 5 for N, r in dil.items()}
    by_order, worst = {}, 0.0
    for N, r in table.items():
        cf, chi_cs = single_species_closed_form(phi, f0[N])
        by_order[str(N)] = {"f_N_dilute": float(f0[N]), **{q: [r[q], cf[q]] for q in ("eta", "eta_k", "eta_c")}}
        worst = max(worst, *(abs(r[q] / cf[q] - 1) for q in ("eta", "eta_k", "eta_c")))
    conv, _ = single_species_closed_form(phi, mp.mpf(F_INF))
    top = table[nmax]
    return {
        "formula": "eta*_N = (5/8) f_N (1 + 8 phi chi/5)^2/chi + 96 phi^2 chi/(5 pi); "
        "eta_k*_N = (5/8) f_N (1 + 8 phi chi/5)/chi; chi = (1 - phi/2)/(1 - phi)^3 (Carnahan-Starling)",
        "chi_CS": chi_cs,
        "chi_rel_diff_kinmix_vs_CS": max(abs(chi[i][j] / chi_cs - 1) for i in range(2) for j in range(2)),
        "by_order": by_order,
        "by_order_layout": "[this mixture's exact value, closed form with the dilute f_N at phi = 0]",
        "by_order_max_rel_diff": worst,
        "f_inf": F_INF,
        "converged_closed_form_f_inf": conv,
        "converged_rel_diff_N{}_vs_f_inf".format(nmax): {q: top[q] / conv[q] - 1 for q in ("eta", "eta_k", "eta_c")},
    }


def single_species_checks(nmax, kinmix_python):
    """x1 -> identical species: dilute Sonine factors and the dense closed form (CS chi)."""
    dil = orders_table(Fr(1, 2), Fr(1), Fr(1), Fr(1, 10**12), nmax, gh_chi(Fr(1, 2), 1, 1, Fr(1, 10**12)))
    f = {N: r["eta"] / 0.625 for N, r in dil.items()}  # eta*_dilute(N=1) = 5/8 exactly
    phi = Fr(3, 10)
    chi_cs = (1 - 0.15) / 0.7**3
    dense = orders_table(Fr(3, 10), Fr(1), Fr(1), phi, nmax, kinmix_values(kinmix_python, [(0.3, 1, 1, 0.3)])[0]["chi"])
    closed = {
        N: 0.625 * f[N] * (1 + 1.6 * 0.3 * chi_cs) ** 2 / chi_cs + 96 * 0.09 * chi_cs / (5 * math.pi) for N in dense
    }
    native, _ = native_pykingas(0.5, 1, 1, phi, range(1, 6), single=True)
    return {
        "description": "species 1 = species 2 (m1/m2 = sigma1/sigma2 = 1); chi = Carnahan-Starling",
        "dilute_sonine_factor_f_N": {str(N): v for N, v in f.items()},
        "dilute_checks": {
            "f_2 exact 205/202 (Chapman-Cowling)": [f[2], 205 / 202],
            "f_inf 1.016034 (Pekeris-Alterman 1957, Loyalka et al. 2007)": [f[nmax], 1.016034],
        },
        "dense_phi": 0.3,
        "dense_x1": 0.3,
        "chi_CS": chi_cs,
        "dense_eta": {str(N): r["eta"] for N, r in dense.items()},
        "dense_closed_form": {str(N): v for N, v in closed.items()},
        "dense_closed_form_formula": "eta*_N = (5/8) f_N (1 + 8 phi chi/5)^2/chi + 96 phi^2 chi/(5 pi)",
        "dense_pykingas_single_component_kB_fixed": {str(N): v["kB_fixed"] for N, v in native.items()},
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nmax", type=int, default=12, help="highest Sonine order (default 12)")
    ap.add_argument("--kinmix-python", default=str(REPO / ".venv" / "bin" / "python"))
    ap.add_argument("--out", default=str(REPO / "tests" / "data" / "enskog_reference.json"))
    ap.add_argument("--dps", type=int, default=40, help="mpmath digits (default 40)")
    args = ap.parse_args(argv)
    mp.mp.dps = args.dps
    from importlib.metadata import version

    km = kinmix_values(args.kinmix_python, [c[1:] for c in MIXTURES])

    mixtures = []
    for (name, x1, mr, dr, phi), kv in zip(MIXTURES, km):
        chi = kv["chi"]
        chi_own = gh_chi(x1, mr, dr, phi)
        native, chi_pyk = native_pykingas(x1, mr, dr, phi, range(1, min(6, args.nmax) + 1))
        table = orders_table(x1, mr, dr, phi, args.nmax, chi)
        for N, nat in native.items():
            table[N]["eta_pykingas_native"] = nat["raw"]
            table[N]["eta_pykingas_native_kB_fixed"] = nat["kB_fixed"]
        inc = [abs(table[N]["eta"] - table[N - 1]["eta"]) for N in range(2, args.nmax + 1)]
        top = table[args.nmax]

        def rel(a, b):
            return max(abs(a[i][j] - b[i][j]) / abs(b[i][j]) for i in range(2) for j in range(2))

        ok5 = [N for N in native if N <= 5]
        entry = {
            "name": name,
            "x1": float(x1),
            "mass_ratio": float(mr),
            "diameter_ratio": float(dr),
            "phi": float(phi),
            "alpha": 1.0,
            "dim": 3,
            "chi": chi,
            "orders": {str(N): r for N, r in table.items()},
            "sonine_order": args.nmax,
            "eta": top["eta"],
            "eta_k": top["eta_k"],
            "eta_c": top["eta_c"],
            "eta_k_species": top["eta_k_species"],
            "truncation_error": inc[-1],
            "truncation_error_conservative": max(inc[-3:]),
            "checks": {
                "chi_pykingas_internal": chi_pyk,
                "chi_rel_diff_pykingas_vs_kinmix": rel(chi_pyk, chi),
                "chi_rel_diff_formula_vs_kinmix": float(rel(chi_own, chi)),
                "gdh_first_sonine_kinmix": kv["gdh"],
                "N1_minus_gdh": table[1]["eta"] - kv["gdh"]["eta"],
                "pykingas_native_N<=5_max_rel_diff_kB_fixed": max(
                    abs(table[N]["eta_pykingas_native_kB_fixed"] / table[N]["eta"] - 1) for N in ok5
                ),
                "eta_monotone_in_N": all(table[N]["eta"] >= table[N - 1]["eta"] for N in range(2, args.nmax + 1)),
            },
        }
        if name == "A":
            entry["checks"]["reference_N4"] = [REFERENCE_A_N4, table[4]["eta"]]
        if mr == 1 and dr == 1:
            entry["checks"]["single_component_closed_form"] = single_species_limit_checks(phi, table, chi, args.nmax)
        mixtures.append(entry)
        print(f"{name}: " + "  ".join(f"N={N}:{r['eta']:.7f}" for N, r in table.items()), file=sys.stderr)

    out = {
        "source": (
            "revised Enskog theory (pykingas 2.0.0 HardSphere equations: Tompson-Tipton-Loyalka "
            "Sonine brackets), evaluated in exact rational arithmetic + mpmath by "
            "benchmarks/exact_enskog/make_reference.py; pykingas' own double-precision values are "
            "listed per order for N <= 6 (eta_pykingas_native) and are corrupt at N = 6 (int "
            "overflow of (r+1)! in HardSphere::w_integral)"
        ),
        "pykingas_version": version("pykingas"),
        "chi": "grundke-henderson (kinmix values)",
        "definitions": {
            "eta": "nu eta/(n T), nu = sqrt(pi) n sigma_12^2 sqrt(2T/m_12), m_12 = m1 m2/(m1+m2)",
            "eta_k": "kinetic part (kT/2) sum_i x_i b_i^(0)",
            "eta_c": "eta - eta_k: collisional transfer (K'_i - 1) + instantaneous (eta'') part",
            "orders": "N = number of Sonine terms per species (N = 1: first Sonine = kinmix GDH at alpha = 1)",
            "truncation_error": "|eta(N_max) - eta(N_max - 1)|; truncation_error_conservative: largest of "
            "the last three increments (eta increases monotonically with N)",
        },
        "mixtures": mixtures,
        "single_species": single_species_checks(args.nmax, args.kinmix_python),
    }
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
