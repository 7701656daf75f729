"""Time to solution against a peer code: PySPH's 2D dam break (WCSPH) and ours (MPS), the same
case at the same resolution to the same end time, at 1 and 2 threads, with both surge fronts
against Martin & Moyce (1952).

The case: the collapse of a water column of width L and height 2L (Koshizuka & Oka 1996; Martin &
Moyce 1952, reference/martin_moyce_1952_n2.csv), run to T = t sqrt(2 g / L) = 2.5 (before the
surge reaches the far wall, at Z = 4), at L / spacing = 66.7:

* PySPH 1.0b2, ``pysph.examples.dam_break_2d`` (WCSPH scheme, Wendland quintic kernel, PEC
  integrator, adaptive time step: the example's defaults) at ``--dx 0.015`` on its 1 m column,
  12,234 particles (fluid and 4 wall layers). The example builds its particles with the ``h`` and
  ``m`` of its module-level ``dx = 0.03`` whatever ``--dx`` says (h = 1.3 x 0.03 = 2.6 dx at
  dx = 0.015: four times the neighbours), so this script subclasses its application class
  (:class:`DamBreak2D`) and sets h = hdx dx and m = rho dx^2 on every particle: the fair run.
  Threads: OpenMP (``--openmp``, OMP_NUM_THREADS), at 1 thread too.
* ours, ``config/scenes/dam_break.yaml`` (L = 0.146 m) at d0 = 2.19 mm, 11,284 particles.
  Threads: NUMBA_NUM_THREADS.

Each case runs in its own process, PySPH in an interpreter that has it (``--pysph-python``, or
$PYSPH_PYTHON, default this one; PySPH is optional: where ``import pysph`` fails, ours is still
timed). Time to solution is the wall time of the time loop only: PySPH's ``solve()`` (what it
logs as "Run took"; its setup, which compiles its kernels into ~/.pysph on the first run, is
left out), and our ``mps.run.run`` after a short warm-up run in the same process (numba's
compilation left out). Neither writes output files (PySPH ``--disable-output``; ours with no
snapshots or frames).

Surge front: the leading edge (+ half a spacing) of the fluid within 0.01 m x (nominal L / 0.146 m)
of the floor, from the back wall's face; ours from its gauge recorder (``gauges.front_below_z_m``,
every <= 0.01 s as in the scene, landing on the end time), PySPH's from its particles after every
step. Z = x_front / L and T use the column width as built, the front at t = 0, so that Z = 1 at
t = 0 in both: ours 0.1467 m (67 columns of d0 = 2.19 mm for the nominal 0.146 m = 66.7 d0),
PySPH's 1.015 m (67 columns 1/66 m apart: the example spaces its block by linspace, so its fluid is
1.015 x 2.015 m, not the nominal 1 x 2 m); the RMS with the nominal widths (0.146 m, 1 m; as
tests/validation/test_dam_break_martin_moyce_1952.py and the example's own post-processing
measure) is printed too. Each code runs to T_end by the wider of its two widths. dZ vs Martin &
Moyce at its points in T = 0.5..2.5 and the RMS: :func:`mps.studies.surge_front_error`.

Single-thread figures come first. Threads collapse when another process holds a core (both codes
ran 3-4x slower at 2 threads than at 1 on a machine with another job on both cores), so run this
on an idle machine; the process CPU time of the single-thread runs is printed too, the steadier
figure on a shared machine. ``--repeat`` runs each case again (round-robin) and prints the median.

    python benchmarks/bench_peers.py [--quick] [--threads 1,2] [--repeat 1] [--pysph-python PATH]
                                     [--no-pysph] [--save runs.json]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
G = 9.81
L_MPS = 0.146  # our column width (config/scenes/dam_break.yaml)
FRONT_BELOW = 0.01  # m above the floor, for L = 0.146 m (the scene's gauges.front_below_z_m)
T_END = 2.5  # T = t sqrt(2 g / L)
FULL = {"mps_d0": 0.00219, "pysph_dx": 0.015, "T_end": T_END}  # L / spacing = 66.7 in both
QUICK = {"mps_d0": 0.00438, "pysph_dx": 0.03, "T_end": 1.5}  # L / spacing = 33.3
INSTALL = ("PySPH not found ({why}): timing ours only. To time PySPH too, install it into a venv "
           "(`pip install pysph==1.0b2` builds it from source in a few minutes; it needs Cython, mako, "
           "compyle and a C compiler), e.g. `python3 -m venv /tmp/pysph_venv && /tmp/pysph_venv/bin/pip "
           "install pysph==1.0b2`, then pass --pysph-python /tmp/pysph_venv/bin/python (or set "
           "PYSPH_PYTHON); or install this project's `peers` extra into this venv.")


def measure_mps(d0: float, T_end: float) -> dict:
    import math
    import time

    import numpy as np

    from mps.run import run, setup
    from mps.scene import load_scene

    base = [f"d0={d0}", "output.snapshot_times_s=[]", "output.frame_interval_s=0"]
    scene_path = REPO / "config/scenes/dam_break.yaml"
    warm = setup(load_scene(scene_path, base + ["t_end=0.005"]))  # compiles (or loads) the kernels
    run(warm, log=None)
    built = float(warm.recorder.front[0])  # the column as built: the front at t = 0
    # to T_end by the wider width; up to a whole ns: mps.run rounds its event times to 1e-9 s and
    # drops those past t_end, so an end time finer than that would lose its last step (and gauge)
    t_end = math.ceil(1e9 * T_end / math.sqrt(2 * G / max(built, L_MPS))) / 1e9
    # the gauges (and so the front) every <= 0.01 s (the scene's interval), landing on t_end
    interval = t_end / float(np.ceil(t_end / 0.01 - 1e-9))
    sim = setup(load_scene(scene_path, base + [f"t_end={t_end!r}", f"gauges.interval_s={interval!r}"]))
    c0 = time.process_time()
    run(sim, log=None)
    cpu = time.process_time() - c0
    rec = sim.recorder
    return {"particles": int(sim.state.n), "fluid": int(sim.counts["liquid"]), "wall_s": sim.wall_time, "cpu_s": cpu,
            "steps": len(sim.diagnostics["dt"]), "t": [float(v) for v in rec.times],
            "front": [float(v) for v in rec.front], "L": float(rec.front[0]), "L_nominal": L_MPS, "spacing": d0}


def measure_pysph(dx: float, T_end: float, openmp: bool) -> dict:
    """Runs in an interpreter with PySPH (numpy and pysph only: no mps import here)."""
    import math
    import time

    import numpy as np
    from pysph.examples import dam_break_2d as example

    class FairDamBreak2D(example.DamBreak2D):
        """The example with h = hdx dx and m = rho dx^2 from --dx (not from its module-level dx)
        and the surge front recorded after every step."""

        def create_particles(self):
            fluid, boundary = super().create_particles()
            for pa in (fluid, boundary):
                pa.h[:] = self.h
                pa.m[:] = example.ro * self.dx ** 2
            # the wall faces: half a spacing in from the innermost layer of the back wall (beside
            # the column) and of the floor (below it)
            x0, y0, half = fluid.x.min(), fluid.y.min(), 0.5 * self.dx
            back = (boundary.x < x0 - half) & (boundary.y > y0 - half)
            floor = (boundary.y < y0 - half) & (boundary.x > x0 - half)
            self.wall_x = float(boundary.x[back].max()) + half
            self.floor_y = float(boundary.y[floor].max()) + half
            self.column = float(fluid.x.max()) + 0.5 * self.dx - self.wall_x  # L as built
            self.band = FRONT_BELOW / L_MPS * example.fluid_column_width  # ours: 0.01 m for 0.146 m
            self.times, self.fronts = [], []
            self._record(0.0, fluid)
            return [fluid, boundary]

        def _record(self, t, fluid):
            x, y = fluid.x, fluid.y
            near = y < self.floor_y + self.band
            self.times.append(float(t))
            self.fronts.append(float(x[near].max()) + 0.5 * self.dx - self.wall_x if near.any() else math.nan)

        def post_step(self, solver):
            self._record(solver.t, self.particles[0])  # [fluid, boundary]

    out_dir = tempfile.mkdtemp(prefix="bench_peers_pysph_")
    try:
        app = FairDamBreak2D(fname="dam_break_2d", output_dir=out_dir)
        argv = ["--dx", str(dx), "-d", out_dir, "--disable-output", "-q"] + (["--openmp"] if openmp else [])
        app.setup(argv)  # compiles the kernels (cached in ~/.pysph), builds the particles
        # to T_end by the built width and by the nominal one (1 m), whichever is later
        # (+ 1e-4: its solver may stop up to eps tf short of tf)
        width = max(app.column, example.fluid_column_width)
        app.solver.set_final_time((T_end + 1e-4) / math.sqrt(2 * G / width))
        t0, c0 = time.perf_counter(), time.process_time()
        app.solve()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        n = sum(pa.get_number_of_particles() for pa in app.particles)
        fluid = app.particles[0]
        return {"particles": int(n), "fluid": int(fluid.get_number_of_particles()), "wall_s": wall, "cpu_s": cpu,
                "steps": int(app.solver.count), "t": app.times, "front": app.fronts, "L": app.column,
                "L_nominal": float(example.fluid_column_width), "spacing": dx, "h": float(np.mean(fluid.h))}
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)


def pysph_status(python: str) -> str | None:
    """PySPH's version in ``python``, or None (with the reason printed) where it is not there."""
    try:
        out = subprocess.run([python, "-c", "import pysph; print(pysph.__version__)"], capture_output=True,
                             text=True)
    except OSError as err:
        print(INSTALL.format(why=f"{python}: {err.strerror}"))
        return None
    if out.returncode != 0:
        last = (out.stderr.strip().splitlines() or ["import failed"])[-1]
        print(INSTALL.format(why=f"{python}: {last}"))
        return None
    return out.stdout.strip()


def child(engine: str, python: str, nt: int, cfg: dict) -> dict:
    env = dict(os.environ, NUMBA_NUM_THREADS=str(nt), OMP_NUM_THREADS=str(nt))
    cmd = [python, __file__, "--child", engine, "--T-end", str(cfg["T_end"]),
           "--spacing", str(cfg["mps_d0"] if engine == "mps" else cfg["pysph_dx"])]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=REPO)
    if out.returncode != 0:
        raise RuntimeError(f"{engine} at {nt} thread(s) failed:\n{out.stderr[-4000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def front_error(run: dict, T_end: float, width: str = "L") -> dict:
    """dZ and its RMS over T = 0.5..T_end with L the column as built ("L") or nominal ("L_nominal")."""
    from mps.studies import surge_front_error

    return surge_front_error(run["t"], run["front"], run[width], G, t_range=(0.5, T_end))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", default=None, help="comma-separated thread counts (default 1,2; 1 with --quick)")
    ap.add_argument("--quick", action="store_true",
                    help=f"L / spacing = 33.3 (ours d0 = {QUICK['mps_d0']}, PySPH dx = {QUICK['pysph_dx']}) to "
                         f"T = {QUICK['T_end']}, 1 thread unless --threads is given: a check run of under a minute")
    ap.add_argument("--repeat", type=int, default=1, help="fresh processes per case; the median time is printed")
    ap.add_argument("--pysph-python", default=os.environ.get("PYSPH_PYTHON", sys.executable),
                    help="interpreter that has PySPH (default $PYSPH_PYTHON, else this one)")
    ap.add_argument("--no-pysph", action="store_true", help="time ours only")
    ap.add_argument("--save", metavar="FILE.json", help="write every run (times, fronts) to this file")
    ap.add_argument("--child", choices=["mps", "pysph"], help=argparse.SUPPRESS)
    ap.add_argument("--T-end", type=float, default=T_END, help=argparse.SUPPRESS)
    ap.add_argument("--spacing", type=float, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child == "mps":
        print(json.dumps(measure_mps(args.spacing, args.T_end)))
        return 0
    if args.child == "pysph":
        print(json.dumps(measure_pysph(args.spacing, args.T_end, openmp=True)))
        return 0

    cfg = QUICK if args.quick else FULL
    threads = [int(t) for t in (args.threads or ("1" if args.quick else "1,2")).split(",")]
    version = None if args.no_pysph else pysph_status(args.pysph_python)
    engines = (["pysph"] if version else []) + ["mps"]
    python = {"pysph": args.pysph_python, "mps": sys.executable}
    label = version or ("(skipped)" if args.no_pysph else "(not installed)")
    print(f"dam break to T = {cfg['T_end']}, L / spacing = {L_MPS / cfg['mps_d0']:.1f}: "
          f"PySPH {label} dam_break_2d WCSPH dx = {cfg['pysph_dx']} m, "
          f"ours dam_break.yaml d0 = {cfg['mps_d0']} m; threads {threads}, {args.repeat} run(s) each")
    if version:
        print("  (the first PySPH run of a size compiles its kernels into ~/.pysph: untimed, it can take a minute)")
    runs = {}  # (engine, threads) -> runs
    for nt in threads:
        for _ in range(max(1, args.repeat)):
            for engine in engines:  # round-robin: the machine's drift falls on both alike
                try:
                    r = child(engine, python[engine], nt, cfg)
                except RuntimeError as err:
                    print(err, file=sys.stderr)
                    return 1
                runs.setdefault((engine, nt), []).append(r)
                print(f"  {engine:5s} {nt} thread(s): {r['wall_s']:7.1f} s (process CPU {r['cpu_s']:.1f} s), "
                      f"{r['steps']} steps, "
                      f"{r['particles']} particles ({r['fluid']} fluid), load {os.getloadavg()[0]:.2f}", flush=True)

    if args.save:
        Path(args.save).write_text(json.dumps({f"{e} {nt}": rs for (e, nt), rs in runs.items()}))
    both = ("pysph", "mps")

    def wall(engine, nt, key="wall_s"):
        rs = runs.get((engine, nt))
        return statistics.median(r[key] for r in rs) if rs else None

    def row(label, values, fmt, unit="", ratio=True):
        cells = [format(v, fmt) + unit if v is not None else "-" for v in values]
        q = values[0] / values[1] if ratio and None not in values and values[1] else None
        print(f"| {label} | {cells[0]} | {cells[1]} | {format(q, '.2f') + 'x' if q is not None else ''} |")

    first = {e: runs[(e, threads[0])][0] for e in engines}  # the sizes and the fronts: the first run

    def val(e, key):
        return first[e][key] if e in first else None

    errors = {e: front_error(first[e], cfg["T_end"]) for e in engines}
    nominal = {e: front_error(first[e], cfg["T_end"], "L_nominal") for e in engines}
    print("\n| | PySPH | mps | PySPH / mps |\n|---|---|---|---|")
    row("particles", [val(e, "particles") for e in both], ",", ratio=False)
    row("fluid particles", [val(e, "fluid") for e in both], ",", ratio=False)
    row("L / spacing, nominal", [val(e, "L_nominal") / val(e, "spacing") if e in first else None for e in both],
        ".1f", ratio=False)
    row("L / spacing, as built", [val(e, "L") / val(e, "spacing") if e in first else None for e in both], ".1f",
        ratio=False)
    row("time steps", [val(e, "steps") for e in both], ",")
    for nt in threads:
        row(f"time to solution, {nt} thread{'s' if nt > 1 else ''}", [wall(e, nt) for e in both], ".1f", " s")
        if nt == 1:  # on a loaded machine the steadier single-thread figure (no waiting for a core)
            row("  process CPU time, 1 thread", [wall(e, nt, "cpu_s") for e in both], ".1f", " s")
    if len(threads) > 1:
        lo, hi = threads[0], threads[-1]
        row(f"speed-up {lo} -> {hi} threads",
            [wall(e, lo) / wall(e, hi) if e in first else None for e in both], ".2f", "x", ratio=False)
    row(f"front RMS dZ vs Martin & Moyce, T 0.5-{cfg['T_end']}",
        [errors[e]["rms_dZ"] if e in errors else None for e in both], ".3f")
    row("the same with the nominal L (1 m, 0.146 m)",
        [nominal[e]["rms_dZ"] if e in nominal else None for e in both], ".3f")
    print("\ndZ = Z_sim - Z_exp at T = " + ", ".join(f"{t:.2f}" for t in errors["mps"]["T"])
          + f" (the first {threads[0]}-thread run; L as built):")
    for e in engines:
        print(f"  {e:5s} " + ", ".join(f"{v:+.3f}" for v in errors[e]["dZ"]))
    for e in engines:
        vals = [front_error(r, cfg["T_end"])["rms_dZ"] for (engine, _), rs in runs.items() if engine == e for r in rs]
        if max(vals) - min(vals) > 5e-4:
            print(f"  {e}: RMS dZ of each run (in thread-count order): " + ", ".join(f"{v:.3f}" for v in vals))
    for (e, nt), rs in sorted(runs.items()):
        if len(rs) > 1:
            print(f"  {e} {nt} thread(s), {len(rs)} runs: " + ", ".join(f"{r['wall_s']:.1f}" for r in rs) + " s")
    if not version:
        print("\nPySPH: not timed (see above).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
