"""Compile the engine into the numba cache on both cores before the runs that need it.

``python -m mps warm [--scheme NAME ...]``: on a cold cache a run spends about a minute compiling
on one core before its first step (the landslide at d0 = 1 cm: ~65 s; the step kernels are
cached per checkout, ``cache=True``). Most of it is the PPE solver, in two independent halves:
the AMG set-up (build and refresh of a hierarchy, ~33 s) and the preconditioned CG with its
V-cycle (~17 s, one thread). So two processes share the work:

- part 0 builds and refreshes a hierarchy on a small synthetic lattice Laplacian (the solver's
  own ``SACGSolver``, no solve), then runs a few steps of the single-phase scene (dam break);
- part 1 compiles the CG from its argument types alone (no hierarchy needed, ``_solve_types``),
  then runs a few steps of the two-phase scene (landslide), whose set-up by then is cached.

Each ``--scheme`` adds its kernels (both scenes with that scheme). Nothing is written outside
the numba cache (the short runs go to a temporary directory). With a warm cache it takes a few
seconds. ``make run`` and ``make test`` call it first.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from mps.schemes import SCHEMES

REPO = Path(__file__).resolve().parents[1]
SCENES = REPO / "config" / "scenes"
# a few steps of a coarse version of each scene: every kernel of a step is reached, the
# refresh of a kept hierarchy included (a free surface that moves changes PPE rows)
SHORT = ("t_end=0.02", "output.snapshot_times_s=[0.02]")
PART_SCENES = ({"scene": "dam_break", "sets": ("d0=0.02",)},  # part 0: single phase
               {"scene": "landslide", "sets": ("d0=0.04",)})  # part 1: two phases
SMOOTHER = "gauss_seidel"  # sa_cg, every shipped scene's solver.method


def _lattice_system(nx: int, nz: int, surface: np.ndarray):
    """The 5-point Laplacian of an nx x nz lattice of particles whose ``surface`` ones (a boolean
    mask over the particles) are Dirichlet (p = 0, no row), as a :class:`PPESystem` in the split
    CSR the assembler writes (int32 pattern, float64 values, ``mps.ppe.formats``)."""
    from mps.ppe.assembly import PPESystem

    interior = np.flatnonzero(~surface)
    row_of = np.full(nx * nz, -1, dtype=np.int64)
    row_of[interior] = np.arange(interior.size)
    m = interior.size
    ptr = np.zeros(m + 1, dtype=np.int32)
    mid = np.empty(m, dtype=np.int32)
    cols: list[int] = []
    for r, i in enumerate(interior):
        ix, iz = divmod(int(i), nz)
        nbrs = [(ix + dx) * nz + iz + dz for dx, dz in ((-1, 0), (0, -1), (0, 1), (1, 0))
                if 0 <= ix + dx < nx and 0 <= iz + dz < nz]
        rows = sorted(int(row_of[j]) for j in nbrs if row_of[j] >= 0)
        mid[r] = ptr[r] + sum(c < r for c in rows)  # the lower half ends where the upper begins
        cols += rows
        ptr[r + 1] = ptr[r] + len(rows)
    col = np.asarray(cols, dtype=np.int32)
    val = np.full(col.size, -1.0)
    diag = np.full(m, 4.0)
    particle_of_row = interior.astype(np.int64)
    return PPESystem(None, None, None, np.ones(m), particle_of_row, split=(ptr, mid, col, val, diag))


def _compile_set_up():
    """Build a hierarchy, refresh it where the Dirichlet set changed, and reuse it unchanged:
    the three set-up paths of :class:`mps.ppe.amg_reuse.SACGSolver`, without a solve. Returns
    the solver (one build, one refresh) and the last system."""
    from mps.ppe.amg_reuse import SACGSolver
    from mps.ppe.formats import split_arrays

    nx, nz = 48, 40  # 1,872 rows: three levels, like the scenes' systems
    top = np.zeros(nx * nz, dtype=bool)
    top[nz - 1::nz] = True
    moved = top.copy()
    moved[nz * (nx // 2) + nz - 2] = True  # one particle joins the free surface
    solver = SACGSolver(nx * nz)  # its build and refresh steps, called as its __call__ calls them
    first = _lattice_system(nx, nz, top)
    solver._build(first, *split_arrays(first))
    for surface in (moved, moved):  # refreshed, then kept as it is
        system = _lattice_system(nx, nz, surface)
        solver._kept(system, *split_arrays(system))
    return solver, system


def _solve_types():
    """The numba signature of every ``mps.ppe.krylov.AMG_PCG`` solve as the stepper calls it:
    (Hierarchy, b, x, rtol, max_iterations) with the field types ``build_hierarchy`` returns."""
    from numba import typeof, types

    from mps.ppe.amg_setup import Hierarchy, Level, Transfer

    i32, f64 = np.zeros(1, dtype=np.int32), np.zeros(1)
    level = typeof(Level(i32, i32, i32, f64, f64, f64))
    transfer = typeof(Transfer(np.zeros((1, 1), dtype=np.int32), np.zeros((1, 1)), np.zeros(1, dtype=np.int64),
                               i32, f64))
    hierarchy = types.NamedTuple((types.ListType(level), types.ListType(transfer), typeof(np.zeros((1, 1)))),
                                 Hierarchy)
    return (hierarchy, typeof(f64), typeof(f64), types.float64, types.int64)


def _compile_solve(smoother: str) -> None:
    from mps.ppe.krylov import AMG_PCG

    AMG_PCG[smoother].compile(_solve_types())


def _short_runs(part: int, schemes: list[str], tmp: Path) -> None:
    """A few steps of the part's scene with each scheme (stores in ``tmp``)."""
    from mps.run import run_to_store
    from mps.scene import load_scene

    spec = PART_SCENES[part]
    for scheme in schemes:
        scene = load_scene(SCENES / f"{spec['scene']}.yaml", [*spec["sets"], *SHORT, f"scheme={scheme}"])
        run_to_store(scene, tmp / f"{spec['scene']}_{scheme}.zarr", log=None)


def run_part(part: int, schemes: list[str]) -> None:
    """One process's share (see the module docstring)."""
    if part == 0:
        _compile_set_up()
    else:
        _compile_solve(SMOOTHER)
    with tempfile.TemporaryDirectory(prefix="mps_warm_") as tmp:
        _short_runs(part, schemes, Path(tmp))


def warm(schemes: list[str]) -> list[str]:
    """Both parts side by side, one single-thread process each; returns their failures."""
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH")) if p)
    args = [a for s in schemes for a in ("--scheme", s)]
    procs = [subprocess.Popen([sys.executable, "-m", "mps.warm", "--part", str(part), *args], cwd=REPO, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True) for part in (0, 1)]
    failures = []
    for part, proc in enumerate(procs):
        out, _ = proc.communicate()
        if proc.returncode != 0:
            failures.append(f"part {part} (exit {proc.returncode}): {out[-3000:]}")
    return failures


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m mps warm", description=__doc__.splitlines()[0])
    ap.add_argument("--scheme", dest="schemes", action="append", choices=sorted(SCHEMES),
                    help="compile this scheme's kernels too (repeatable; default: paper)")
    ap.add_argument("--part", type=int, choices=(0, 1), help=argparse.SUPPRESS)  # one process's share
    return ap


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    schemes = args.schemes or ["paper"]
    if args.part is not None:
        run_part(args.part, schemes)
        return 0
    start = time.perf_counter()
    failures = warm(schemes)
    for failure in failures:
        print(failure, file=sys.stderr)
    print(f"[mps] numba cache warm ({', '.join(schemes)}) in {time.perf_counter() - start:.0f} s", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
