"""Cost of one time step by stage: dam break at ~18,000 and ~70,000 particles, 1 and 2 threads,
plus the two-phase landslide (to show what the solid phase costs, and that a one-phase scene
pays nothing for it), and the two dam breaks again with the ``stabilized`` scheme.

Prints ms per step by stage, PPE iterations and microseconds per particle-step. Each case runs
``--repeat`` times (default 3), each in its own process with NUMBA_NUM_THREADS set, in rounds
(each round runs every case once, so a 70k / 18k ratio is also given within each round, where
the VM's drift hits both cases alike); a run warms up (compilation, first steps), then times
``--steps`` steps; the median run is reported, with the spread of all. It also prints how
many PPE rows change per step (particles entering or leaving the free surface): each changed
row ages the AMG hierarchy kept across steps unless it is refreshed there (``solver.amg_refresh``,
the default), which is what decides how often it is rebuilt.
Single-thread figures come first; numba threads collapse when another process holds a core,
so run this on an idle machine. The process CPU time per step is printed next to the wall
time: on a shared machine it is the steadier figure of the single-thread cases (it leaves out
time spent waiting for a core), and the load average is printed too.

    python benchmarks/bench_step.py [--steps 60] [--threads 1,2] [--cases 0,1,2,3,4] [--quick]
                                    [--start T] [--until T] [--set solver.amg_reuse_steps=3 ...]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

CASES = [  # (label, scene, overrides)
    ("dam break 18k", "config/scenes/dam_break.yaml", ["d0=0.0017"]),
    ("dam break 70k", "config/scenes/dam_break.yaml", ["d0=0.000835"]),
    ("landslide d0=1cm (two-phase)", "config/scenes/landslide.yaml", []),
    # the same two dam breaks with the `stabilized` scheme: its mixed source keeps the PND noise
    # from growing with the step count (the `paper` source's noise does, and 70k takes twice the
    # steps), so few PPE rows change per step at either size and the 70k / 18k ratio shows the
    # engine's own scaling (docs/notes/performance.md §4)
    ("dam break 18k, stabilized scheme", "config/scenes/dam_break.yaml", ["d0=0.0017", "scheme=stabilized"]),
    ("dam break 70k, stabilized scheme", "config/scenes/dam_break.yaml", ["d0=0.000835", "scheme=stabilized"]),
]
RATIO_PAIRS = [(0, 1, "default (paper) scheme"), (3, 4, "stabilized scheme")]  # (18k case, 70k case)


def measure(scene_path: str, overrides: list[str], steps: int, warmup: int, until: float | None = None,
            start: float = 0.0) -> dict:
    import numpy as np

    from mps.model import courant_dt
    from mps.run import setup
    from mps.scene import load_scene
    from mps.step import Stepper

    sim = setup(load_scene(scene_path, overrides))
    s, prm = sim.state, sim.params
    stepper = Stepper(s, prm, sim.bounds.box)
    fluid = s.kind <= 1

    churn = []  # PPE rows changed per step, in the timed steps
    churn_seconds = 0.0  # spent counting them, left out of the step times

    def advance(n, count_churn=False):
        """n steps, or (n = None) steps until the simulated time reaches ``until``."""
        nonlocal churn_seconds
        its = []
        while (len(its) < n) if n is not None else (s.time < until):
            v_max = float(np.sqrt((s.u[fluid] ** 2 + s.w[fluid] ** 2).max()))
            had_row = stepper.ppe.row_of >= 0  # the particles with a PPE row in the last step
            its.append(stepper.step(s, courant_dt(v_max, prm)).iterations)
            if count_churn:
                t = time.perf_counter()
                churn.append(int(np.count_nonzero(had_row != (stepper.ppe.row_of >= 0))))
                churn_seconds += time.perf_counter() - t
        return its

    while s.time < start:  # untimed, to the later part of a run (``--start``)
        advance(1)
    advance(warmup)
    builds0 = getattr(stepper.solve, "builds", 0)
    refreshes0 = getattr(stepper.solve, "refreshes", 0)
    solve_parts0 = dict(getattr(stepper.solve, "seconds", {}))
    t_timed = float(s.time)
    stepper.stage_seconds.clear()
    t0 = time.perf_counter()
    c0 = time.process_time()
    its = advance(None if until else steps, count_churn=True)
    steps = len(its)
    wall = time.perf_counter() - t0 - churn_seconds
    cpu = time.process_time() - c0 - churn_seconds
    n = s.n
    return {
        "particles": n,
        "counts": sim.counts,
        "ms_per_step": 1e3 * wall / steps,
        "cpu_ms_per_step": 1e3 * cpu / steps,
        "us_per_particle_step": 1e6 * wall / steps / n,
        "steps": steps,
        "t_end": float(s.time),
        "iterations": float(np.mean(its)),
        "amg_builds": getattr(stepper.solve, "builds", 0) - builds0,
        "amg_refreshes": getattr(stepper.solve, "refreshes", 0) - refreshes0,
        "rows_changed": float(np.mean(churn)),
        "stages_ms": {k: 1e3 * v / steps for k, v in stepper.stage_seconds.items()},
        "solve_parts_ms": {k: 1e3 * (v - solve_parts0[k]) / steps
                           for k, v in getattr(stepper.solve, "seconds", {}).items()},
        "t_timed": t_timed,
        "solver": prm.solver,
    }


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--threads", default=None, help="comma-separated thread counts (default 1,2; 1 with --quick)")
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    ap.add_argument("--quick", action="store_true",
                    help="only the 18k dam break, 30 steps, 1 thread unless --threads is given")
    ap.add_argument("--cases", default=None, help="comma-separated case numbers (0: 18k, 1: 70k, 2: landslide, "
                         "3 / 4: 18k / 70k with the stabilized scheme)")
    ap.add_argument("--repeat", type=int, default=3,
                    help="fresh processes per case; the median run is printed (this VM's speed drifts "
                         "by up to ~40%% between runs minutes apart)")
    ap.add_argument("--until", type=float, default=None, metavar="T",
                    help="time every step after the warm-up until the simulated time reaches T s instead "
                         "of --steps steps (the whole run: 70k takes ~2x the steps of 18k to a given time, "
                         "and the later, splashing part of the run costs more per step)")
    ap.add_argument("--start", type=float, default=0.0, metavar="T",
                    help="run untimed until the simulated time reaches T s first, then warm up and time "
                         "(the landslide after t = 1 s refreshes its PPE hierarchy at most steps)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="scene override added to every case (as in `python -m mps run --set`)")
    args = ap.parse_args()
    if args.child:
        case = CASES[int(args.child[0])]
        print(json.dumps(measure(case[1], case[2] + args.set, args.steps, args.warmup, args.until, args.start)))
        return 0
    threads = [int(t) for t in (args.threads or ("1" if args.quick else "1,2")).split(",")]
    cases = [0] if args.quick else range(len(CASES))
    if args.cases:
        cases = [int(k) for k in args.cases.split(",")]
    steps = 30 if args.quick else args.steps
    results = {}  # (case, threads) -> the median run
    rounds = {}  # (case, threads) -> every run, in round order
    for nt in threads:
        env = dict(os.environ, NUMBA_NUM_THREADS=str(nt))
        extra = ([a for kv in args.set for a in ("--set", kv)] + (["--until", str(args.until)] if args.until else [])
                 + ["--start", str(args.start)])
        # round-robin: round r runs every case once, so the VM's drift (up to ~40% within
        # minutes) falls on the cases of one round alike and a ratio is taken within a round
        for _ in range(max(1, args.repeat)):
            for k in cases:
                out = subprocess.run([sys.executable, __file__, "--child", str(k), "x", "--steps", str(steps),
                                      "--warmup", str(args.warmup), *extra], env=env, capture_output=True,
                                     text=True)
                if out.returncode != 0:
                    print(out.stderr, file=sys.stderr)
                    return 1
                rounds.setdefault((k, nt), []).append(json.loads(out.stdout.strip().splitlines()[-1]))
        for k in cases:
            runs = sorted(rounds[(k, nt)], key=lambda run: run["ms_per_step"])
            r = runs[len(runs) // 2]  # the median run, with its stages
            results[(k, nt)] = r
            label = CASES[k][0]
            print(f"\n{label}: {r['particles']} particles {r['counts']}, {nt} thread(s), solver {r['solver']}")
            if len(runs) > 1:
                print(f"  {len(runs)} runs: " + ", ".join(f"{run['ms_per_step']:.2f}" for run in runs)
                      + " ms/step; the median run:")
            print(f"  {r['ms_per_step']:.2f} ms/step (process CPU {r['cpu_ms_per_step']:.2f}), "
                  f"{r['us_per_particle_step']:.3f} us/particle-step, {r['iterations']:.1f} PPE iterations, "
                  f"AMG hierarchies built in {r['steps']} timed steps (t = {r['t_timed']:.4f} "
                  f"to {r['t_end']:.4f} s): "
                  f"{r['amg_builds']}, refreshed: {r.get('amg_refreshes', 0)}, "
                  f"load {os.getloadavg()[0]:.2f}")
            print(f"  PPE rows changed per step (particles entering or leaving the free surface): "
                  f"{r['rows_changed']:.1f}")
            for stage, ms in sorted(r["stages_ms"].items(), key=lambda kv: -kv[1]):
                print(f"    {stage:22s} {ms:8.3f} ms")
                if stage == "ppe_solve" and r["solve_parts_ms"]:
                    parts = r["solve_parts_ms"]
                    print(f"      of which CG {parts['pcg']:.3f}, kept hierarchy refreshed or matched "
                          f"{parts['kept']:.3f}, hierarchies built {parts['build']:.3f} ms")
            if not r["counts"].get("solid"):
                print("    mixture viscosity: not run (no solid particles)")
            else:
                print("    mixture viscosity: fused into viscosity_predictor")
    for small, large, scheme in RATIO_PAIRS:
        for nt in threads:
            if (small, nt) in results and (large, nt) in results:
                ratio = results[(large, nt)]["us_per_particle_step"] / results[(small, nt)]["us_per_particle_step"]
                per_round = [b["us_per_particle_step"] / a["us_per_particle_step"]
                             for a, b in zip(rounds[(small, nt)], rounds[(large, nt)], strict=True)]
                print(f"\ncost per particle-step 70k / 18k, {scheme}, {nt} thread(s): {ratio:.2f}x "
                      f"(target <= 1.3x); within each round: " + ", ".join(f"{q:.2f}" for q in per_round)
                      + f" (median {statistics.median(per_round):.2f}x)")
                # the same per fluid particle: the wall and dummy layers grow with the perimeter
                # (1 / d0), the fluid with the area (1 / d0^2), so the two cases mix them differently
                a, b = results[(small, nt)], results[(large, nt)]
                fluid = [r["counts"]["liquid"] + r["counts"]["solid"] for r in (a, b)]
                per_fluid = (b["ms_per_step"] / fluid[1]) / (a["ms_per_step"] / fluid[0])
                print(f"  per fluid particle-step: {per_fluid:.2f}x (fluid {fluid[0]} of {a['particles']} "
                      f"and {fluid[1]} of {b['particles']} particles)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
