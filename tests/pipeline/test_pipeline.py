"""The Snakemake pipeline end to end on config/quick.yaml, then its caching (docs/pipeline.md).

The repository's Snakefile, workflow/, config/ and mps/ are copied to a temporary directory
(mtimes kept, numba caches included) and the whole DAG is run there with `snakemake -c1` (a test worker holds one core).
The caching tests then edit one thing at a time in the copy and check with `snakemake -n`
which rules would rerun. Runs in a few minutes on 2 cores.
"""

from __future__ import annotations

import csv
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from mps.analysis import gauge_record, gauges_from, main_crest
from mps.store import is_complete, open_group, root_attrs
from tests.conftest import assert_same_arrays

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")
QUICK = ["--configfile", "config/quick.yaml"]
ALL_STAGES = {"run_multiphase", "extract", "setup_single", "run_single", "compare"}

pytestmark = pytest.mark.slow


def _snakemake(work: Path, *args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    return subprocess.run([SNAKEMAKE, *args, *QUICK], cwd=work, env=env, capture_output=True, text=True,
                          timeout=timeout)


def dry_jobs(work: Path, *targets: str) -> dict[str, int]:
    """Jobs per rule that `snakemake -n TARGETS` would run (the local rule `all` and the target
    rules left out)."""
    res = _snakemake(work, "-n", *targets)
    assert res.returncode == 0, res.stdout + res.stderr
    out = res.stdout + res.stderr
    if "Nothing to be done" in out:
        return {}
    stats = out.split("Job stats:", 1)[1].split("Reasons:", 1)[0]
    counts = {m[0]: int(m[1]) for m in re.findall(r"^(\w+)\s+(\d+)\s*$", stats, flags=re.MULTILINE)}
    assert counts, out
    return {k: v for k, v in counts.items() if k not in ("total", "all", *targets)}


def build_targets(work: Path, label: str, *targets: str, timeout: float = 3600) -> Path:
    """Build TARGETS on one core in a checkout copy (a test worker holds one); asserts success."""
    start = time.perf_counter()
    res = _snakemake(work, "-c1", *targets, timeout=timeout)
    assert res.returncode == 0, (res.stdout + res.stderr)[-4000:]
    print(f"{label}: {time.perf_counter() - start:.0f} s")
    return work


def dry_run(work: Path) -> set[str]:
    """Rules `snakemake -n` would run (the local rule `all` left out)."""
    return set(dry_jobs(work))


def copy_checkout(work: Path, names=("Snakefile", "workflow", "config", "mps")) -> Path:
    """Copy the parts of the repository a pipeline run needs (mtimes kept, numba caches included)."""
    ignore = shutil.ignore_patterns("results", ".snakemake", "*.pyc")
    for name in names:
        src = REPO / name
        if src.is_dir():
            shutil.copytree(src, work / name, ignore=ignore)
        else:
            shutil.copy2(src, work / name)
    return work


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    work = copy_checkout(tmp_path_factory.mktemp("pipeline"))
    start = time.perf_counter()
    res = _snakemake(work, "-c1")
    elapsed = time.perf_counter() - start
    assert res.returncode == 0, (res.stdout + res.stderr)[-4000:]
    print(f"quick pipeline: {elapsed:.0f} s")
    return work


# --------------------------------------------------------------------------------------------- outputs


def test_every_output_exists_and_stores_are_complete(quick):
    r = quick / "results"
    for f in ["figures/gauges.png", "figures/snapshots_multiphase.png", "figures/snapshots_flat.png",
              "figures/snapshots_bed.png", "tables/gauges.csv", "tables/paper_findings.md"]:
        assert (r / f).stat().st_size > 0, f
    for store in ["multiphase/run/run.zarr", "extract/extract.zarr", "single/flat/setup/particles.zarr",
                  "single/bed/setup/particles.zarr", "single/flat/run/run.zarr", "single/bed/run/run.zarr"]:
        assert is_complete(r / store), store
    for log in ["run_multiphase", "extract", "setup_single_flat", "setup_single_bed", "run_single_flat",
                "run_single_bed", "compare"]:
        assert (r / "logs" / f"{log}.log").stat().st_size > 0
    assert "[mps] landslide: done" in (r / "logs/run_multiphase.log").read_text()


def test_extract_numbers_are_sane(quick):
    path = quick / "results/extract/extract.zarr"
    a = root_attrs(path)
    assert a["V_m2"] > 0 and a["H_m"] > 0
    assert a["W_m"] == pytest.approx(a["V_m2"] / a["H_m"])
    col = open_group(path, "column")
    assert float(col.V) == pytest.approx(a["V_m2"])
    bed = open_group(path, "frozen_bed")
    assert bed.sizes["particle"] == a["n_sediment"] and a["n_sediment_below"] > 0
    assert np.all(np.isfinite(bed.x.values))


def test_single_phase_particles(quick):
    for variant in ("flat", "bed"):
        p = open_group(quick / f"results/single/{variant}/setup/particles.zarr", "particles")
        assert not np.any(p.kind.values == 1)  # no solid phase
        assert np.count_nonzero(p.source.values == 1) > 0  # the column
    bed = open_group(quick / "results/single/bed/setup/particles.zarr", "particles")
    frozen = bed.source.values == 3
    assert np.count_nonzero(frozen) > 0 and set(np.unique(bed.kind.values[frozen])) <= {2, 3}
    assert (quick / "results/single/bed/setup/overlap_scan.csv").exists()


def test_gauge_records_and_crests(quick):
    for run in ("multiphase/run", "single/flat/run", "single/bed/run"):
        g = open_group(quick / f"results/{run}/run.zarr", "gauges")
        assert g.sizes["time"] > 100
        assert np.all(np.isfinite(g.eta.values[:, 0]))

    rows = list(csv.DictReader((quick / "results/tables/gauges.csv").open()))
    assert [r["run"] for r in rows] == ["multiphase", "flat", "bed"]
    for r in rows:
        assert float(r["crest_1m_m"]) > 0 and float(r["crest_3m_m"]) > 0
        assert float(r["crest_time_3m_s"]) > float(r["crest_time_1m_s"])
    md = (quick / "results/tables/paper_findings.md").read_text()
    assert md.count("\n| ") >= 12 and "findings hold" in md


# --------------------------------------------------------------------------------------------- caching


def test_completed_run_is_up_to_date(quick):
    assert dry_run(quick) == set()


def edit_quick_config(work: Path, change) -> str:
    """Apply ``change`` to config/quick.yaml of a checkout copy; returns the original text."""
    path = work / "config/quick.yaml"
    original = path.read_text()
    cfg = yaml.safe_load(original)
    change(cfg)
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    return original


@pytest.mark.parametrize(("case", "change", "expected"), [
    ("single", lambda c: c.setdefault("single", {}).update(wall_pnd_ratio=0.95),
     {"setup_single", "run_single", "compare"}),
    ("plot", lambda c: c["compare"]["plot"].update(dpi=90), {"compare"}),
    ("multiphase physics", lambda c: c["multiphase"]["set"].update({"physics.solid.density_kg_m3": 2000.0}),
     ALL_STAGES),
    ("threads", lambda c: c["threads"].update(multiphase=2), set()),
])
def test_config_edit_reruns_only_its_stages(quick, case, change, expected):
    path = quick / "config/quick.yaml"
    original = edit_quick_config(quick, change)
    try:
        assert dry_run(quick) == expected, case
    finally:
        path.write_text(original)
    assert dry_run(quick) == set()


def test_comment_only_edit_reruns_nothing(quick):
    for name in ("config/quick.yaml", "config/config.yaml"):
        path = quick / name
        original = path.read_text()
        path.write_text("# a comment-only edit\n" + original.replace("\n", "  # note\n", 1))
        try:
            assert dry_run(quick) == set(), name
        finally:
            path.write_text(original)


CODE_MODULES = [
    ("mps/terms/viscosity.py", ALL_STAGES),
    ("mps/analysis.py", {"extract", "setup_single", "run_single", "compare"}),
    ("mps/variants.py", {"setup_single", "run_single", "compare"}),
    ("mps/ensemble.py", set()),  # the members' tables only: no stage of the main chain
]


@pytest.mark.parametrize(("module", "expected"), CODE_MODULES)
def test_engine_code_edit_reruns_the_stages_that_use_it(quick, module, expected):
    path = quick / module
    original = path.read_text()
    path.write_text(original + "\n_EDITED = 1\n")  # a statement: the code fingerprint changes
    try:
        assert dry_run(quick) == expected, module
    finally:
        path.write_text(original)
    # the same content again (newer mtime): the fingerprint is as before, nothing reruns
    assert dry_run(quick) == set()


@pytest.mark.parametrize("module", [m for m, _ in CODE_MODULES])
def test_comment_and_docstring_edits_of_the_code_rerun_nothing(quick, module):
    path = quick / module
    original = path.read_text()
    assert original.startswith('"""'), module
    edited = '"""Edited docstring: ' + original[3:].replace("\n", "  # an edited comment\n", 1)
    path.write_text("# a new comment\n" + edited + "\n# a comment at the end\n")
    try:
        assert dry_run(quick) == set(), module
    finally:
        path.write_text(original)


def test_config_schema_rejects_unknown_keys(quick):
    (quick / "config/bad.yaml").write_text(json.dumps({"single": {"colour": "blue"}}))
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    res = subprocess.run([SNAKEMAKE, "-n", "--configfile", "config/bad.yaml"], cwd=quick, env=env,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode != 0 and "colour" in res.stdout + res.stderr


# --------------------------------------------------------------------------------------------- blow-ups


def test_blown_up_run_keeps_its_diagnosis_store(tmp_path):
    """The main multiphase run made to blow up in its first steps (checks.max_speed_m_s = 0.01,
    handed over by --config as a string and read back as the number): its job fails and the
    diagnosis store is kept in the job's log directory results/logs/failed/multiphase/
    (snakemake removes the outputs of a failed job, not its logs). The sensitivity run of the
    same scene runs with --status: the blow-up is its recorded result and the job succeeds."""
    work = copy_checkout(tmp_path)
    sens = "results/sensitivity/rho_s_1600/run"
    res = _snakemake(work, "-c1", "-k", "results/multiphase/run", sens,
                     "--config", "multiphase={set: {checks.max_speed_m_s: 0.01}}")
    out = res.stdout + res.stderr
    assert res.returncode != 0, out[-3000:]
    assert "Error in rule run_multiphase" in out and "Error in rule sensitivity_run" not in out, out[-3000:]
    assert not (work / "results/multiphase/run").exists()
    failed = work / "results/logs/failed/multiphase/run.failed.zarr"
    assert failed.is_dir() and not is_complete(failed)
    assert root_attrs(failed)["scene"]
    log = (work / "results/logs/run_multiphase.log").read_text()
    assert log.startswith("multiphase: {") and '"checks.max_speed_m_s":0.01' in log.splitlines()[0]
    assert "the diagnosis store is kept in results/logs/failed/multiphase/run.failed.zarr" in log
    status = json.loads((work / sens / "status.json").read_text())
    assert status["status"] == "failed" and status["time"] >= 0
    assert (work / sens / "run.failed.zarr").is_dir()
    assert not (work / "results/failed").exists()


# --------------------------------------------------------------------------------------------- restarts


def _processes_running(cwd: Path) -> list[int]:
    """pids of `python -m mps run` processes working in ``cwd``."""
    pids = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cmd = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            here = os.readlink(proc / "cwd")
        except OSError:
            continue
        if "-m mps run" in cmd and Path(here) == cwd:
            pids.append(int(proc.name))
    return pids


def test_killed_job_resumes_from_its_checkpoint(quick, tmp_path):
    """SIGKILL the multiphase run inside snakemake once it has a checkpoint: the job fails, no
    complete store is left, and rerunning snakemake resumes from the checkpoint and ends with
    the same arrays as the uninterrupted quick pipeline."""
    import signal

    work = tmp_path / "killed"
    work.mkdir()
    copy_checkout(work)
    target = "results/multiphase/run"
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    proc = subprocess.Popen([SNAKEMAKE, "-c1", target, *QUICK], cwd=work, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    checkpoints = work / "results/checkpoints/multiphase"
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline and proc.poll() is None:
        if checkpoints.is_dir() and any(p.name.startswith("step-") and is_complete(p) for p in checkpoints.iterdir()):
            break
        time.sleep(0.1)
    pids = _processes_running(work)
    assert pids, "the multiphase run was not running"
    for pid in pids:
        os.kill(pid, signal.SIGKILL)
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode != 0, out
    store = work / target / "run.zarr"
    assert not is_complete(store), "a killed job left a store that looks complete"
    res = _snakemake(work, "-c1", target)
    assert res.returncode == 0, (res.stdout + res.stderr)[-3000:]
    log = (work / "results/logs/run_multiphase.log").read_text()
    assert "resuming from checkpoint" in log, log[-2000:]
    assert root_attrs(store)["resumed_from"]["time"] > 0
    assert_same_arrays(quick / target / "run.zarr", store)
    assert not checkpoints.exists(), "checkpoints outlive the complete run"

# --------------------------------------------------------------------------------------------- targets animations,
# sensitivity and the report (README), on the runs of the quick pipeline above


@pytest.fixture(scope="module")
def extras(quick):
    build_targets(quick, "animations + sensitivity", "animations", "sensitivity", timeout=900)
    return quick


def _video_frames(path: Path, fps: float) -> int:
    """Video frames of an MP4, or of a GIF (whose writer merges repeated frames: total duration x fps)."""
    if path.suffix == ".mp4":
        import imageio_ffmpeg

        return imageio_ffmpeg.count_frames_and_secs(str(path))[0]
    from PIL import Image

    with Image.open(path) as im:
        total_ms = 0
        for k in range(im.n_frames):
            im.seek(k)
            total_ms += im.info["duration"]
    return round(total_ms * fps / 1000)


def test_animations_show_every_frame_of_every_run(extras):
    from mps.animation import open_frames, playback

    cfg = yaml.safe_load((extras / "config/config.yaml").read_text())["animations"]
    cfg.update(yaml.safe_load((extras / "config/quick.yaml").read_text())["animations"])
    videos = sorted((extras / "results/animations").iterdir())
    assert [v.stem for v in videos] == ["bed", "flat", "multiphase"]
    assert len({v.suffix for v in videos}) == 1 and videos[0].suffix in (".mp4", ".gif")
    for video, run in zip(videos, ("single/bed/run", "single/flat/run", "multiphase/run"), strict=True):
        frames, group = open_frames(extras / f"results/{run}/run.zarr")
        times = frames.time.values
        assert group == "frames" and len(times) >= 100  # every 0.02 s of the quick runs' 2.8 s
        plan = playback(times, cfg["speed"], None if cfg["fps"] == "auto" else cfg["fps"], cfg["hold_last_s"])
        assert plan.index.tolist() == list(range(len(times)))  # every stored frame is shown, in order
        assert _video_frames(video, plan.fps) == plan.n_video_frames, video
        log = (extras / f"results/logs/animate_{video.stem}.log").read_text()
        assert f"{len(times)} stored frames (frames), {len(times)} shown -> {plan.n_video_frames} video frames" in log


def test_sensitivity_reruns_the_landslide_for_each_rho_s(extras):

    rows = list(csv.DictReader((extras / "results/tables/sensitivity_rho_s.csv").open()))
    assert [float(r["rho_s_kg_m3"]) for r in rows] == [1600.0, 2000.0, 2650.0]
    assert (extras / "results/figures/sensitivity_rho_s.png").stat().st_size > 0
    # 2650 kg/m^3 is the main run's own density: reused, not run twice
    assert not (extras / "results/sensitivity/rho_s_2650").exists()
    etas = {}
    for rho in (1600, 2000):
        store = extras / f"results/sensitivity/rho_s_{rho}/run/run.zarr"
        scene = json.loads(root_attrs(store)["scene"])
        assert scene["physics"]["solid"]["density_kg_m3"] == rho
        assert scene["d0"] == 0.025 and scene["t_end"] == 2.8  # the quick multiphase.set is kept
        etas[rho] = open_group(store, "gauges").eta.values
    assert not np.allclose(etas[1600], etas[2000], equal_nan=True)  # the density matters
    for r in rows:  # no quick-config run blows up (a failed one would be a row without crests)
        assert r["status"] == "complete" and r["cause"] == ""
        assert float(r["crest_1m_m"]) > 0 and float(r["crest_3m_m"]) > 0
        # the fluid that left the tank, next to the result: read from the run's own diagnostics
        assert float(r["lost_volume_m2"]) >= 0 and 0 <= float(r["lost_fraction"]) <= 1


def test_sensitivity_and_animation_edits_rerun_only_their_jobs(extras):
    assert dry_jobs(extras, "animations", "sensitivity") == {}
    path = extras / "config/quick.yaml"
    original = edit_quick_config(extras, lambda c: c["sensitivity"].update(rho_s_kg_m3=[1600, 2000, 2650, 3000]))
    try:
        assert dry_jobs(extras, "sensitivity") == {"sensitivity_run": 1, "sensitivity_gauges": 1}
    finally:
        path.write_text(original)
    original = edit_quick_config(extras, lambda c: c["animations"].update(fps=12))
    try:
        assert dry_jobs(extras, "animations", "sensitivity") == {"animate": 3}
    finally:
        path.write_text(original)


def test_report_gathers_every_figure_with_its_config(extras):
    res = _snakemake(extras, "--report", "report.html", "all", "animations", "sensitivity")
    assert res.returncode == 0, (res.stdout + res.stderr)[-4000:]
    html = (extras / "report.html").read_text()
    for name in ["gauges.png", "snapshots_multiphase.png", "snapshots_flat.png", "snapshots_bed.png",
                 "gauges.csv", "paper_findings.md", "sensitivity_rho_s.png", "sensitivity_rho_s.csv",
                 *[v.name for v in (extras / "results/animations").iterdir()]]:
        assert name in html, name
    # captions name the config files and the sections that made each result
    assert "config/config.yaml + config/quick.yaml" in html
    assert "Made by" in html and "physics.solid.density_kg_m3" in html


# --------------------------------------------------------------------------------------------- target readings
# (docs/model.md §7.4) on the runs of the quick pipeline above: one more extraction and 6 more
# single-phase runs at d0 = 0.025 m

# config/quick.yaml keeps heights: [crest]: both origins x both placements, 4 readings (the
# crest-to-trough height of H and of the findings: tests/unit/test_readings.py)
READINGS = [(o, h, p) for o in ("shoreline", "toe") for h in ("crest",)
            for p in ("still_water", "still_water_toe")]
DEFAULT = ("shoreline", "crest", "still_water")


@pytest.fixture(scope="module")
def readings_built(quick):
    return build_targets(quick, "readings (quick)", "readings")


def _rows(path):
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _extract(work, origin, height):
    sub = "results/extract" if (origin, height) == DEFAULT[:2] else f"results/readings/{origin}/{height}/extract"
    return root_attrs(work / sub / "extract.zarr")


def test_every_reading_is_a_row_and_the_default_is_the_compare_table(readings_built):
    rows = _rows(readings_built / "results/tables/readings.csv")
    assert [(r["origin"], r["height"], r["placement"]) for r in rows] == READINGS
    assert [r["default"] for r in rows] == [str(key == DEFAULT) for key in READINGS]
    for r in rows:
        assert r["members"] == "1" and r["findings"] == "12"
        assert int(r["holds"]) == sum(int(r[f"finding_{i}"]) for i in range(1, 13))
    # the default reading's findings are those of compare (same stores, same rules)
    lines = (readings_built / "results/tables/paper_findings.md").read_text().splitlines()
    compare = [line.rstrip(" |").rsplit("| ", 1)[1] == "yes" for line in lines
               if line.startswith("| ") and line[2].isdigit()]
    default = next(r for r in rows if r["default"] == "True")
    assert [default[f"finding_{i}"] == "1" for i in range(1, 13)] == compare
    md = (readings_built / "results/tables/readings.md").read_text()
    assert "| shoreline (default) | crest | still_water |" in md and md.count(" of 12 |") == len(READINGS)


def test_h_follows_the_origin_and_the_height(readings_built):
    multi = readings_built / "results/multiphase/run/run.zarr"
    gauges = open_group(multi, "gauges")
    by_origin = open_group(multi, "gauges_by_origin")
    heights = {}
    for origin in ("shoreline", "toe"):
        crest = main_crest(*gauge_record(gauges_from(gauges, by_origin, origin), 1.0))
        for height, expected in (("crest", crest.height_m), ("crest_to_trough", crest.wave_height_m)):
            if (origin, height, DEFAULT[2]) not in READINGS:
                continue
            ex = _extract(readings_built, origin, height)
            assert ex["H_m"] == pytest.approx(expected, rel=1e-12), (origin, height)
            assert ex["W_m"] == pytest.approx(ex["V_m2"] / ex["H_m"], rel=1e-12)
            heights[(origin, height)] = ex["H_m"]
    assert len(set(heights.values())) == len(heights) == 2  # a column for each origin


def test_the_toe_placement_runs_its_own_column(readings_built):
    x_toe = 0.2 / np.tan(np.radians(10.0))
    for origin, height, placement in READINGS:
        if (origin, height, placement) == DEFAULT:
            continue
        for variant in ("flat", "bed"):
            base = readings_built / f"results/readings/{origin}/{height}/{placement}/{variant}"
            setup = base / "setup/particles.zarr"
            column = json.loads(root_attrs(setup)["scene"])["fluid"][-1]["rectangle"]
            x0 = x_toe if placement == "still_water_toe" else 0.0
            assert column["x_m"][0] == pytest.approx(x0, abs=1e-12)
            ex = _extract(readings_built, origin, height)
            assert column["z_m"] == [0.0, ex["H_m"]]
            assert column["x_m"][1] == pytest.approx(x0 + ex["W_m"], abs=1e-12)
            status = json.loads((base / "run/status.json").read_text())["status"]
            assert status == "complete" or status == "failed"
            if status == "complete":
                assert is_complete(base / "run/run.zarr")


def test_completed_readings_are_up_to_date_and_one_placement_needs_no_new_run(readings_built):
    assert dry_jobs(readings_built, "readings") == {}
    path = readings_built / "config/quick.yaml"
    original = edit_quick_config(readings_built,
                                 lambda c: c.setdefault("readings", {}).update(placements=["still_water"]))
    try:
        assert dry_jobs(readings_built, "readings") == {"readings_table": 1}  # its runs are built already
    finally:
        path.write_text(original)
