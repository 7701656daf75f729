"""Compile the engine once into the checkout's numba cache before the test workers start.

``make test`` runs this first. The pipeline tests copy the checkout (numba caches included,
tests/pipeline/test_pipeline.py ``copy_checkout``) and their jobs import the copy's ``mps``, so a
copy made while the cache is cold compiles the engine again in its own ``__pycache__``, once per
copy. Two processes (one per core) run a few steps of short scenes that together reach the
kernels of every scheme and both phases: the landslide (two-phase) with ``paper`` and
``enhanced``, the dam break (single-phase) with ``stabilized`` and ``enhanced``. With a warm
cache this takes seconds.

    python -m tests.warm_numba
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# (scene, --set items): a few steps each; one list per process
SHORT = ["t_end=0.02", "output.snapshot_times_s=[0.02]"]
RUNS = (
    [("landslide", ["d0=0.04", *SHORT]), ("landslide", ["d0=0.04", "scheme=enhanced", *SHORT])],
    [("dam_break", ["d0=0.02", "scheme=stabilized", *SHORT]), ("dam_break", ["d0=0.02", "scheme=enhanced", *SHORT])],
)


def _command(scene: str, sets: list[str], out: Path) -> list[str]:
    args = [sys.executable, "-m", "mps", "run", str(REPO / "config" / "scenes" / f"{scene}.yaml"), "--out", str(out)]
    for item in sets:
        args += ["--set", item]
    return args


def _run_all(runs, tmp: Path, env: dict, failures: list) -> None:
    for j, (scene, sets) in enumerate(runs):
        res = subprocess.run(_command(scene, sets, tmp / f"{scene}_{j}.zarr"), cwd=REPO, env=env,
                             capture_output=True, text=True)
        if res.returncode != 0:
            failures.append(f"{scene} {sets}: {(res.stdout + res.stderr)[-3000:]}")


def main() -> int:
    start = time.perf_counter()
    env = dict(os.environ, NUMBA_NUM_THREADS="1", PYTHONPATH=str(REPO))
    failures: list[str] = []
    with tempfile.TemporaryDirectory(prefix="mps_warm_") as tmp:
        threads = [threading.Thread(target=_run_all, args=(runs, Path(tmp) / str(k), env, failures))
                   for k, runs in enumerate(RUNS)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    for failure in failures:
        print(failure, file=sys.stderr)
    print(f"numba cache warm in {time.perf_counter() - start:.0f} s")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
