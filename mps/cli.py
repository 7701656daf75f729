"""Command line: ``python -m mps run SCENE.yaml --out STORE.zarr [--set key=value ...]``.

Exit codes: 0 success; 2 bad input (scene, overrides, files); 3 blow-up (the last state is in
``STORE.failed.zarr``, not marked complete). Errors are one line on stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path


def _set_threads(threads: int | None) -> None:
    if threads is None:
        return
    import numba

    if threads < 1 or threads > numba.config.NUMBA_NUM_THREADS:
        raise ValueError(f"--threads {threads}: must be in 1..{numba.config.NUMBA_NUM_THREADS} "
                         "(NUMBA_NUM_THREADS)")
    numba.set_num_threads(threads)


def _check_out(out: str) -> None:
    """``--out`` must be a store path that can be written (checked before any compute)."""
    path = Path(out)
    if path.suffix != ".zarr":
        raise ValueError(f"--out {out!r}: must be a directory ending in .zarr")
    if path.exists() and not path.is_dir():
        raise ValueError(f"--out {out!r}: exists and is not a directory (a store)")


def _excluded(store: str | Path) -> dict | None:
    """The store's ``excluded`` root attribute (per-kind counts, lost volume and fraction of the
    fluid that left the tank, mps.output.excluded_counts), None for a store without one."""
    from mps.store import root_attrs

    try:
        return root_attrs(store).get("excluded")
    except (OSError, ValueError, KeyError):
        return None


def _write_status(path: str, record: dict) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(path).with_suffix(".tmp")
    tmp.write_text(json.dumps(record, indent=1, sort_keys=True))
    tmp.replace(path)


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m mps", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scene to t_end and write its Zarr store")
    run.add_argument("scene", help="scene YAML file (config/scenes/*.yaml)")
    run.add_argument("--out", required=True, help="output store (directory ending in .zarr)")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scene key, dotted for nesting (repeatable)")
    run.add_argument("--initial", help="start from the particles of this store instead of the scene's fill")
    run.add_argument("--threads", type=int, help="numba threads (default: NUMBA_NUM_THREADS)")
    run.add_argument("--quiet", action="store_true", help="no progress lines")
    run.add_argument("--checkpoint", metavar="DIR",
                     help="restart checkpoints go here (default: OUT.checkpoint beside the store); "
                          "a matching checkpoint found there is resumed")
    run.add_argument("--status", help="also write the outcome (complete or failed: step, time, cause) as JSON here;"
                     " with it a blow-up exits 0, since the failure is the recorded result")
    build = sub.add_parser("build", help="write the initial particles of a scene to a store")
    build.add_argument("scene")
    build.add_argument("--out", required=True)
    build.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    vtk = sub.add_parser("export-vtk", help="write a run store's snapshots for ParaView (VTU files + PVD)")
    vtk.add_argument("store", help="run store (.zarr)")
    vtk.add_argument("outdir", help="output directory (<name>_<k>.vtu and <name>.pvd)")
    vtk.add_argument("--allow-incomplete", action="store_true", help="also export a failed run's store")
    sub.add_parser("warm", add_help=False, help="compile the engine into the numba cache on both cores (mps.warm)")
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["warm"]:  # its own options (mps.warm)
        from mps.warm import main as warm_main

        return warm_main(argv[1:])
    args = _parser().parse_args(argv)
    from mps.checks import BlowUp
    from mps.errors import SceneError
    from mps.scene import load_scene
    from mps.store import StoreError

    try:
        if args.command == "export-vtk":
            from mps.export import export_vtk

            pvd = export_vtk(args.store, args.outdir, require_complete=not args.allow_incomplete)
            print(f"[mps] wrote {pvd} (open it in ParaView)", file=sys.stderr)
            return 0
        scene = load_scene(args.scene, args.overrides)
        if getattr(args, "out", None):
            _check_out(args.out)
        if args.command == "build":
            from mps.geometry import build_particles
            from mps.model import re_max_of_scene
            from mps.store import particles_dataset, write_store

            try:
                particles, _, _ = build_particles(scene, re_max_of_scene(scene))
            except ValueError as err:
                raise SceneError(str(err)) from None
            ds = particles_dataset(particles.x, particles.z, particles.u, particles.w, particles.kind)
            write_store(args.out, {"particles": ds}, {"scene": scene, "particle_counts": particles.counts()})
            print(f"[mps] wrote {args.out}: {particles.counts()}", file=sys.stderr)
            return 0
        _set_threads(args.threads)
        from mps.run import failed_path, run_to_store
        from mps.store import read_particles

        initial = read_particles(args.initial) if args.initial else None
        try:
            sim = run_to_store(scene, args.out, initial=initial, log=None if args.quiet else sys.stderr,
                               checkpoint_dir=args.checkpoint)
        except BlowUp as err:
            if not args.status:
                raise
            failed = failed_path(Path(args.out))
            record = {"status": "failed", "step": err.step, "time": err.time, "cause": err.cause,
                      "detail": err.detail, "store": str(failed), "excluded": _excluded(failed)}
            _write_status(args.status, record)
            print(f"mps: {err} (recorded in {args.status})", file=sys.stderr)
            return 0
        if args.status:
            _write_status(args.status, {"status": "complete", "step": sim.state.step, "time": sim.state.time,
                                        "wall_time_s": sim.wall_time, "store": args.out,
                                        "excluded": _excluded(args.out)})
        print(f"[mps] {scene['name']}: done, {sim.state.step} steps in {sim.wall_time:.1f} s "
              f"({1e3 * sim.wall_time / max(sim.state.step, 1):.1f} ms/step) -> {args.out}", file=sys.stderr)
        return 0
    except (SceneError, StoreError, ValueError, OSError) as err:  # bad input: one line, no traceback
        print("mps: error: " + " ".join(str(err).splitlines()), file=sys.stderr)
        return 2
    except BlowUp as err:
        print(f"mps: {err}; last state in {failed_path(Path(args.out))}", file=sys.stderr)
        return 3


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    sys.exit(main())
