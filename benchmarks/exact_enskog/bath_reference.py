"""Exact Enskog shear viscosities of elastic binary hard-sphere mixtures in a stochastic bath, d = 3.

At alpha = 1 the bath keeps every species at ``T_b`` and its Fokker-Planck operator is diagonal in the
Sonine basis (``make_reference.ret_viscosity``, ``friction``), so the revised Enskog equations of
``make_reference.py`` with the drag's terms added give the viscosity converged in the Sonine order.
Writes ``tests/data/enskog_bath_reference.json``: eta*, eta_k*, eta_c* and the species' eta_k* at orders
N = 1..NMAX for mixtures A-C of ``make_reference.py`` at several reduced frictions, with kinmix's
Grundke-Henderson contact values and kinmix's GDH first-Sonine values beside them.

    python3 -m venv /tmp/mpvenv && /tmp/mpvenv/bin/pip install mpmath
    /tmp/mpvenv/bin/python benchmarks/exact_enskog/bath_reference.py [--nmax 8] [--kinmix-python .venv/bin/python]
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

from make_reference import MIXTURES, REPO, ret_viscosity

FRICTIONS = [(0.1, 0.1), (1.0, 1.0), (0.3, 3.0)]


def kinmix_values(python, cases):
    """chi_ij and GDH with the bath from kinmix, for ``(x1, m1/m2, sigma1/sigma2, phi, friction)``."""
    code = (
        "import json, sys\n"
        "from kinmix import Mixture, evaluate, registry\n"
        "out = []\n"
        "for x1, mr, dr, phi, g in json.loads(sys.argv[1]):\n"
        "    mix = Mixture.from_ratios(x1=x1, mass_ratio=mr, diameter_ratio=dr, phi=phi, alpha=1.0)\n"
        "    bath = registry.get('thermostat', 'bath').configured(friction=tuple(g))\n"
        "    r = evaluate(mix, theories=['gdh'], chi='grundke-henderson', thermostat=bath)[0]\n"
        "    out.append({'chi': registry.get('chi', 'grundke-henderson').chi(mix).tolist(),\n"
        "                'gdh': {k: float(getattr(r, k)) for k in ('eta', 'eta_k', 'eta_c')}})\n"
        "print(json.dumps(out))\n"
    )
    res = subprocess.run([python, "-c", code, json.dumps(cases)], capture_output=True, text=True, check=True)
    return json.loads(res.stdout)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nmax", type=int, default=8)
    ap.add_argument("--kinmix-python", default=str(REPO / ".venv" / "bin" / "python"))
    ap.add_argument("--out", default=str(REPO / "tests" / "data" / "enskog_bath_reference.json"))
    args = ap.parse_args(argv)
    cases = [(name, x1, mr, dr, phi, g) for name, x1, mr, dr, phi in MIXTURES if name != "D" for g in FRICTIONS]
    kv = kinmix_values(args.kinmix_python, [[float(v) for v in c[1:5]] + [list(c[5])] for c in cases])
    out = []
    for (name, x1, mr, dr, phi, g), k in zip(cases, kv):
        orders = {N: ret_viscosity(x1, mr, dr, phi, N, k["chi"], friction=g) for N in range(1, args.nmax + 1)}
        last, before = orders[args.nmax], orders[args.nmax - 1]
        out.append(
            {
                "name": name,
                "x1": float(x1),
                "mass_ratio": float(mr),
                "diameter_ratio": float(dr),
                "phi": float(phi),
                "friction": list(g),
                "chi": k["chi"],
                "orders": {str(N): v for N, v in orders.items()},
                "sonine_order": args.nmax,
                "eta": last["eta"],
                "truncation_error": abs(last["eta"] - before["eta"]),
                "gdh_first_sonine_kinmix": k["gdh"],
            }
        )
        print(
            f"{name} friction {g}: N=1 {orders[1]['eta']:.10f} (GDH {k['gdh']['eta']:.10f}), "
            f"N={args.nmax} {last['eta']:.10f}, last step {abs(last['eta'] - before['eta']):.2e}"
        )
    doc = {
        "source": "benchmarks/exact_enskog/bath_reference.py (make_reference.ret_viscosity with the bath's drag)",
        "definitions": "eta* = nu eta/(n T) (kinmix units), alpha = 1, T_i = T_b; friction gamma_i* = gamma_i/nu(T_b)",
        "mixtures": out,
    }
    Path(args.out).write_text(json.dumps(doc, indent=1) + "\n")


if __name__ == "__main__":
    main()
