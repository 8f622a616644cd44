"""What tighter collision majorants would give: candidates per accepted collision, predicted.

The kernel draws candidates of pair (i, j) at the rate of one majorant
``W_max_ij = B_d kappa_ij u_ij + S_d a sigma_ij / 2`` (a running maximum of
``B_d |w| / u_ij``) and accepts with ``max(0, g.s) / W_max``; its candidates per
accepted collision are ``W_max / <B_d |w| + ...>`` over the candidate pairs. This
script takes the steady state of a short default-size run (the velocities at its end,
and its own ``kappa``) and computes, for the same velocities, the candidates per
accepted collision of

* the kernel's majorant (its measured ``kappa``), to check the prediction against the
  run's own count;
* per-speed-class majorants: each species' particles split into ``K`` classes of
  ``|V|`` (equal counts), class pair ``(A, B)`` drawn with weight
  ``n_A n_B W_AB``, ``W_AB = B_d (vmax_A + vmax_B) + S_d a sigma / 2`` -- an exact
  bound for every pair of the classes, whatever their directions -- and a frame slack
  ``s_b`` on it (the kernel's lazy frame stores ``v`` with ``V = c (I - b E) v``, so a
  bound on the stored speeds holds for the physical ones only up to
  ``||I - b E|| = (|b| + sqrt(b^2 + 4))/2``: 1.05 on average for a fold at ``|b| > 0.2``,
  1.13 for today's fold at 0.5).

It is arithmetic on one state, not a kernel: it says how far each majorant could go
(the goal of the issue is <= 2 candidates per accepted collision).

    python benchmarks/majorant_classes.py [--particles 20000]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from kinmix import Mixture
from kinmix.esmc import RunConfig, Simulator
from kinmix.esmc import kernel as K

MIXTURES = {
    "Fig. 1 (m1/m2 = 4)": dict(x1=0.5, mass_ratio=4, diameter_ratio=2, phi=0.1, alpha=0.8),
    "Fig. 2 (m1/m2 = 10)": dict(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7),
    "m1/m2 = 50": dict(x1=0.5, mass_ratio=50, diameter_ratio=1, phi=0.1, alpha=0.8),
}
CLASSES = (1, 2, 4, 8, 16, 32)
SLACKS = (1.0, 1.05, 1.13)


def _mean_rate(Vi, Vj, rng, bd, pairs=400_000):
    """``<B_d |w|>`` over random pairs: a candidate's acceptance times its majorant (the shear
    term of the proposal adds accepted collisions only at order ``(a sigma)^2``)."""
    k = rng.integers(0, len(Vi), pairs)
    l = rng.integers(0, len(Vj), pairs)
    return float(np.mean(bd * np.linalg.norm(Vi[k] - Vj[l], axis=1)))


def _class_majorant(Vi, Vj, nclass, bd, shear, slack):
    """``sum_AB n_A n_B W_AB / (N_i N_j)`` for ``nclass`` equal-count speed classes per species."""
    out = 0.0
    parts = []
    for V in (Vi, Vj):
        speed = np.sort(np.linalg.norm(V, axis=1))
        edges = np.linspace(0, len(speed), nclass + 1).astype(int)
        parts.append([(hi - lo, speed[hi - 1]) for lo, hi in zip(edges[:-1], edges[1:]) if hi > lo])
    for na, va in parts[0]:
        for nb, vb in parts[1]:
            out += na * nb * (bd * slack * (va + vb) + shear)
    return out / (len(Vi) * len(Vj))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=20000)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    head = " | ".join(f"K = {k}" for k in CLASSES)
    print(f"| mixture | pair | kernel (run's count) | slack | {head} |")
    print("|---|---|---|---|" + "---|" * len(CLASSES))
    for name, kwargs in MIXTURES.items():
        mix = Mixture.from_ratios(**kwargs)
        sim = Simulator(mix)
        cfg = RunConfig(particles=args.particles, replicas=1, seed=1, collisions_per_particle=200, workers=1)
        cfg = sim.resolve(cfg)
        rep = sim.prepare(cfg)[0]  # the design's smallest a*
        astar = rep.astar
        rep.advance(200.0, cfg.time_step, cfg.sample_every)
        p, st = rep.params, rep.state
        d = p.dim
        bd, sd = K.hemisphere_flux(d), K.sphere_area(d)
        V = K.physical_velocities(st.v, st.frame)
        ts, _ = rep.temperatures()
        starts = K.species_starts(p.counts)
        table = rep.sample_table()
        col = {c: i for i, c in enumerate(K.sample_columns(p.n_species))}
        measured = table[:, col["candidates"]].sum() / table[:, col["accepted"]].sum()
        for i in range(p.n_species):
            for j in range(p.n_species):
                Vi = V[starts[i] : starts[i] + p.counts[i]]
                Vj = V[starts[j] : starts[j] + p.counts[j]]
                u = math.sqrt(ts[i] / p.masses[i] + ts[j] / p.masses[j])
                shear = sd * rep.shear_rate * p.sigma[i, j] / 2
                rate = _mean_rate(Vi, Vj, rng, bd)
                kernel = (bd * st.kappa[i, j] * u + shear) / rate
                for slack in SLACKS:
                    cells = " | ".join(f"{_class_majorant(Vi, Vj, k, bd, shear, slack) / rate:.2f}" for k in CLASSES)
                    first = f"{kernel:.2f} ({measured:.2f} all pairs)" if slack == SLACKS[0] else ""
                    print(f"| {name}, a* = {astar:.3g} | {i + 1}{j + 1} | {first} | {slack:g} | {cells} |", flush=True)


if __name__ == "__main__":
    main()
