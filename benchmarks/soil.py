"""Soil engine throughput and accuracy: Drucker–Prager column collapses.

    python benchmarks/soil.py [--threads 2] [--dx 0.01 0.005] [--alpha 0.1] [--lube] [--skip-throughput]

Throughput: a 1.0 x 0.5 m sand column at geostatic rest in its box (dx = 0.005 m, about 20 k soil
particles), the full soil step (artificial stress, fused soil pass, Verlet update with the
Drucker–Prager return, neighbour sort) for 200 steps; particle-steps count every particle
(boundary included); compile time apart (``warmup``).
Accuracy: the Bui et al. (2008) aluminium-bar collapse (L0 = 0.2 m, H0 = 0.1 m, φ = 19.8°, c = 0,
E = 5.84 MPa, ν = 0.3, ρ = 2650 kg/m³) for 1 s at each dx and artificial-viscosity α (= β): runout
(L − L0)/L0 against the reference 1.2, height at the back wall against H0. ``--lube``: sand
(φ = 32°) at aspect ratios a = H0/L0 = 0.5 and 2 against Lube et al. (2005) (L − L0)/L0 = 1.2 a.
Two fronts: the tip (mean of the 3 farthest particles) and the deposit body (last 1 cm bin from the back
wall whose surface is at least H0/10 high). Measured (box L0 + 3.5 H0 + 5 cm, t = 1 s, Verlet, Coulomb
floor with φ_w = φ, i.e. ``--wall-friction-deg 19.8``; sph/soil_pass.py): the body converges with α = β = 0.1 (0.85/0.90/0.90 at H0/dx =
10/20/40), less so with α = 0 (0.70/1.05/1.15); the tip does not (0.87/1.13/1.35 with α = 0.1,
1.30/1.62/1.87 with α = 0; before the Coulomb floor 0.87/1.17/1.40 and 1.93/1.97/1.99): it is a sheet
one or two particles thick, launched faster at finer dx; it then stops at about 0.8 μ g. The default
(no ``--wall-friction-deg``) is the no-slip mirror floor, the scenes' default.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numba
import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "sph"))  # the engine's test fixtures

from sph.integrate import Numerics, Simulation, WaterParams  # noqa: E402
from sph.particles import PHASE_SOIL  # noqa: E402
from sph.soil import SoilParams  # noqa: E402
from sph_builders import column_in_box  # noqa: E402

BUI_RUNOUT = 1.2
LAWS = Path(__file__).resolve().parents[1] / "tests" / "data" / "granular_collapse_runout_scaling_laws.csv"
ALUMINIUM = dict(density=2650.0, friction_angle_deg=19.8, cohesion_pa=0.0, youngs_modulus_pa=5.84e6,
                 poisson_ratio=0.3)


def throughput(threads: int, dx: float = 0.005, steps: int = 200) -> dict:
    """Particle-steps per second of the soil step on a large column at rest."""
    soil = SoilParams(density=2000.0, friction_angle_deg=30.0, youngs_modulus_pa=10e6, poisson_ratio=0.3)
    p, domain = column_in_box(1.0, 0.5, dx, soil)
    sim = Simulation(p, dx, WaterParams(), Numerics(), None, domain, threads=threads, soil=soil)
    compile_s = sim.warmup()
    numba.set_num_threads(sim.threads)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        sim.step()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    n_soil = int(np.count_nonzero(p.phase == PHASE_SOIL))
    return {"n": sim.n_particles, "soil": n_soil, "steps": steps, "wall": wall, "cpu": cpu, "compile": compile_s,
            "rate": sim.n_particles * steps / wall}


def collapse(L0: float, H0: float, dx: float, soil: SoilParams, threads: int, t_end: float = 1.0) -> dict:
    """Column against the back wall of a long box, released at t = 0: runout, back height, final speed."""
    box = L0 + 3.5 * H0 + 0.05
    p, domain = column_in_box(L0, H0, dx, soil, box_length=box, box_height=1.5 * H0)
    sim = Simulation(p, dx, WaterParams(), Numerics(), None, domain, threads=threads, soil=soil)
    sim.warmup()
    ids = p.phase == PHASE_SOIL
    t0 = time.perf_counter()
    sim.advance_to(t_end)
    wall = time.perf_counter() - t0
    st = sim.state()
    x, z = st["x"][ids], st["z"][ids]
    front = np.sort(x)[-3:].mean() + dx / 2
    return {"runout": (front - L0) / L0, "body": (deposit_front(x, z, dx, H0 / 10) - L0) / L0,
            "back": (z[x < dx].max() + dx / 2) / H0,
            "vmax": float(np.max(np.hypot(st["vx"][ids], st["vz"][ids]))), "steps": sim.steps, "wall": wall,
            "n_soil": int(ids.sum())}


def deposit_front(x, z, dx: float, thick: float, bin_width: float = 0.01) -> float:
    """End of the deposit body: right edge of the last bin, counted from the back wall, whose surface is >= thick."""
    nb = int(x.max() / bin_width) + 2
    top = np.zeros(nb)
    np.maximum.at(top, np.minimum((x / bin_width).astype(int), nb - 1), z + dx / 2)
    k = 0
    while k < nb and top[k] >= thick:
        k += 1
    return k * bin_width


def lube_runout(a: float) -> float:
    """Lube et al. (2005) quasi-2D runout (L - L0)/L0 = prefactor a^exponent for the branch holding a."""
    tab = pd.read_csv(LAWS, comment="#")
    rows = tab[tab["source"].str.startswith("Lube et al. 2005") & (tab["quantity"] == "runout")]
    row = rows.iloc[0] if a < 2.3 else rows.iloc[1]  # branches a < 2.3 and a > 2.3
    return float(row["prefactor[-]"] * a ** row["exponent[-]"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--dx", type=float, nargs="+", default=[0.01, 0.005])
    ap.add_argument("--alpha", type=float, nargs="+", default=[0.1])
    ap.add_argument("--wall-friction-deg", type=float, default=None,
                    help="Coulomb wall friction angle (default: the no-slip mirror floor)")
    ap.add_argument("--lube", action="store_true", help="also run the sand columns against Lube et al. (2005)")
    ap.add_argument("--skip-throughput", action="store_true")
    args = ap.parse_args()

    if not args.skip_throughput:
        r = throughput(args.threads)
        print(f"soil step throughput ({args.threads} threads): {r['n']} particles ({r['soil']} soil), "
              f"{r['steps']} steps in {r['wall']:.2f} s (cpu {r['cpu']:.2f} s, compile {r['compile']:.1f} s): "
              f"{r['rate'] / 1e6:.2f} M particle-steps/s")

    print("\nBui et al. (2008) aluminium-bar collapse, 1 s; reference runout (L-L0)/L0 = 1.2, back height = H0")
    print(f"{'dx [m]':>8} {'H0/dx':>6} {'alpha':>6} {'runout':>7} {'error':>7} {'body':>6} {'back/H0':>8} {'vmax':>8} "
          f"{'steps':>6} {'wall [s]':>8}")
    for alpha in args.alpha:
        soil = SoilParams(**ALUMINIUM, av_alpha=alpha, av_beta=alpha, wall_friction_angle_deg=args.wall_friction_deg)
        for dx in args.dx:
            r = collapse(0.2, 0.1, dx, soil, args.threads)
            print(f"{dx:8.4f} {0.1 / dx:6.0f} {alpha:6.3f} {r['runout']:7.3f} {r['runout'] / BUI_RUNOUT - 1:+7.1%} "
                  f"{r['body']:6.2f} {r['back']:8.3f} {r['vmax']:8.1e} {r['steps']:6d} {r['wall']:8.1f}")

    if args.lube:
        print(f"\nSand (phi = 32 deg) vs Lube et al. (2005) ({LAWS.name}): (L-L0)/L0 = 1.2 a for a < 2.3")
        print(f"{'a':>4} {'dx [m]':>8} {'alpha':>6} {'runout':>7} {'Lube':>6} {'error':>7} {'H/H0':>8} {'vmax':>8}")
        for alpha in args.alpha:
            soil = SoilParams(density=2650.0, friction_angle_deg=32.0, youngs_modulus_pa=5.84e6, poisson_ratio=0.3,
                              av_alpha=alpha, av_beta=alpha)
            for a, L0 in ((0.5, 0.2), (2.0, 0.05)):  # H0 = 0.1 m in both
                for dx in args.dx:
                    r = collapse(L0, a * L0, dx, soil, args.threads)
                    law = lube_runout(a)
                    print(f"{a:4.1f} {dx:8.4f} {alpha:6.3f} {r['runout']:7.3f} {law:6.2f} "
                          f"{r['runout'] / law - 1:+7.1%} {r['back']:8.3f} {r['vmax']:8.1e}")


if __name__ == "__main__":
    main()
