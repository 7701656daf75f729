"""The driver: time loop, output schedule, watches. Model (``mps.model``), stepping
(``mps.step``) and output (``mps.output``, ``mps.store``) stay separate; this module only
wires them.

Time steps follow eq. (4) and are shortened to land exactly on gauge, snapshot and frame
times. After every step the watch (``mps.checks``) finds fluid that left the tank; it is
recorded and excluded (``Stepper.exclude``) before the next step, and the run stops once the
excluded fluid passes ``checks.max_lost_fraction`` of the initial fluid.
"""

from __future__ import annotations

import math
import shutil
import sys
import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mps import KIND_EXCLUDED, KIND_NAMES, KIND_SOLID
from mps.checkpoint import Checkpoints, default_directory, describe, fingerprint
from mps.checks import BlowUp, Bounds, default_max_speed, fluid_watch, interior_surface_count
from mps.errors import SceneError
from mps.geometry import Particles, WallGrid, build_particles
from mps.layouts import Layout
from mps.model import Params, State, courant_dt, make_state, params_from_scene, re_max_of_scene, step_to_output
from mps.output import (
    DIAGNOSTICS,
    EXCLUDED_FIELDS,
    EXCLUDED_KINDS,
    SNAPSHOT_FIELDS,
    datasets,
    excluded_counts,
    record_excluded,
    record_frame,
    record_snapshot,
    root_attributes,
)
from mps.probes import GaugeRecorder, flat_bed, recorded_origins
from mps.scene import scene_json
from mps.schemes import SURFACE_COUNT_RATIO
from mps.step import Stepper
from mps.store import write_store


@dataclass
class Simulation:
    scene: dict
    params: Params
    state: State
    layout: Layout
    grid: WallGrid
    bounds: Bounds
    origin_x: float
    counts: dict[str, int]
    diagnostics: dict[str, list] = field(default_factory=lambda: {k: [] for k in DIAGNOSTICS})
    snapshot_times: list[float] = field(default_factory=list)
    snapshots: dict[str, list] = field(default_factory=lambda: {k: [] for k in SNAPSHOT_FIELDS})
    wall_time: float = 0.0
    recorder: GaugeRecorder | None = None
    stepper: Stepper | None = None
    resumed_from: dict | None = None  # step and time of the checkpoint this run resumed from
    initial_kind: np.ndarray | None = None  # kinds at t = 0 (the snapshots' kind)
    frame_times: list[float] = field(default_factory=list)
    frames: dict[str, list] = field(default_factory=lambda: {k: [] for k in ("x", "z", "kind")})
    # last state of every excluded particle (mps.output.EXCLUDED_FIELDS), in the order excluded
    excluded: dict[str, list] = field(default_factory=lambda: {k: [] for k in ("particle", *EXCLUDED_FIELDS)})


def setup(scene: dict, initial: Particles | None = None) -> Simulation:
    """Build particles (or take ``initial``), parameters, state and bounds of a scene."""
    try:
        particles, grid, layout = build_particles(scene, re_max_of_scene(scene))
    except ValueError as err:
        raise SceneError(str(err)) from None
    if initial is not None:
        particles = initial
    params = params_from_scene(scene, particles.kind)
    state = make_state(particles, params)
    # the tank: the extent of its wall particles, open upwards by headroom_m
    walls = particles.kind > KIND_SOLID
    wx, wz = particles.x[walls], particles.z[walls]
    z_top = max(float(wz.max()), float(particles.z.max()))
    box = (float(wx.min()), float(wx.max()), float(wz.min()), z_top + scene["checks"]["headroom_m"])
    max_speed = scene["checks"]["max_speed_m_s"]
    if max_speed is None:
        max_speed = default_max_speed(params.gravity, box[3] - box[2])
    bounds = Bounds(max_speed=max_speed, max_pnd_ratio=scene["checks"]["max_pnd_ratio"], box=box,
                    max_lost_fraction=scene["checks"]["max_lost_fraction"])
    gauges = scene["gauges"]
    origin = gauges.get("origin")
    refs = layout.reference_points
    if origin is None:
        origin = next(iter(refs))
    if origin not in refs:
        raise SceneError(f"scene key gauges.origin = {origin!r}: must be one of {sorted(refs)} for this layout")
    if gauges["rule"] == "volume":  # its flat-bed condition, before any compute
        half_width = gauges["volume_halfwidth_d0"] * params.d0
        for k, x_rel in enumerate(gauges["x_m"]):
            try:
                flat_bed(particles.x, particles.z, particles.kind, x_rel + refs[origin], half_width, params.d0)
            except ValueError as err:
                raise SceneError(f"scene key gauges.x_m.{k} = {x_rel} with gauges.rule = volume: {err}; the "
                                 f"volume rule needs a flat wall bed within volume_halfwidth_d0 * d0 of the gauge "
                                 f"(use rule top_edge there)") from None
    counts = {name: int(np.sum(particles.kind == k)) for k, name in enumerate(KIND_NAMES)}
    return Simulation(scene=scene, params=params, state=state, layout=layout, grid=grid, bounds=bounds,
                      origin_x=refs[origin], counts=counts, initial_kind=state.kind.copy())


def _every(interval: float, t_end: float) -> np.ndarray:
    return np.arange(0, math.floor(t_end / interval + 1e-9) + 1) * interval


def _events(scene: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauge, snapshot and frame times of a scene."""
    t_end = scene["t_end"]
    gauge_times = _every(scene["gauges"]["interval_s"], t_end)
    snaps = np.unique(np.asarray(scene["output"]["snapshot_times_s"], dtype=float))
    interval = scene["output"]["frame_interval_s"]
    frames = _every(interval, t_end) if interval > 0 else np.zeros(0)
    return gauge_times, snaps, frames


class _Progress:
    """Progress of a run: a tqdm bar (simulated time, steps/s, ETA) on a terminal, plain lines
    every ``interval`` wall seconds otherwise (log files, Snakemake)."""

    def __init__(self, log, name: str, t_end: float, interval: float, time0: float, step0: int):
        self.log, self.name, self.t_end, self.interval = log, name, t_end, interval
        self.time0, self.step0 = time0, step0
        self.start = self.last = wallclock.perf_counter()
        self.bar = None
        if log is not None and getattr(log, "isatty", lambda: False)():
            from tqdm import tqdm

            self.bar = tqdm(total=round(t_end, 9), initial=round(time0, 9), desc=name, file=log,
                            unit="s", unit_scale=False, dynamic_ncols=True,
                            bar_format="{desc}: t = {n:.3f}/{total:.3f} s |{bar}| {postfix} [{elapsed}<{remaining}]")

    def update(self, s: State, dt: float) -> None:
        if self.log is None:
            return
        now = wallclock.perf_counter()
        rate = (s.step - self.step0) / max(now - self.start, 1e-12)
        if self.bar is not None:
            self.bar.set_postfix_str(f"step {s.step}, {rate:.1f} steps/s", refresh=False)
            self.bar.update(dt)
        elif now - self.last >= self.interval:
            done = s.time - self.time0
            eta = (self.t_end - s.time) / max(done, 1e-12) * (now - self.start)
            print(f"[mps] {self.name}: t = {s.time:.3f} / {self.t_end:.3f} s, step {s.step}, "
                  f"{rate:.1f} steps/s, ETA {eta:.0f} s", file=self.log, flush=True)
            self.last = now

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run(sim: Simulation, log=sys.stderr, checkpoints: Checkpoints | None = None) -> None:
    """Advance ``sim`` to t_end, recording probes; raises :class:`BlowUp` on a tripped watch.

    With ``checkpoints`` the run resumes from the latest matching checkpoint, if any, and
    writes one every ``output.checkpoint_interval_s`` of simulated time (at the first gauge or
    snapshot time at or after each multiple, so the step sequence is the same with or without
    checkpoints).
    """
    scene, prm, s = sim.scene, sim.params, sim.state
    t_end = scene["t_end"]
    gauge_times, snap_times, frame_times = _events(scene)
    origins = recorded_origins(sim.layout.reference_points, sim.layout.x_range, scene["gauges"], prm.d0,
                               s.x, s.z, s.kind)
    recorder = GaugeRecorder(scene["gauges"], prm.d0, sim.origin_x, prm.has_solid, origins)
    sim.recorder = recorder
    stepper = Stepper(s, prm, sim.bounds.box)
    sim.stepper = stepper
    resume = checkpoints.latest() if checkpoints is not None else None
    if resume is not None:
        checkpoints.restore(resume, sim, stepper)
        sim.resumed_from = {"step": s.step, "time": s.time}
        if log is not None:
            print(f"[mps] {scene['name']}: resuming from checkpoint {describe(resume)} ({resume})",
                  file=log, flush=True)
    else:
        stepper.prime(s)
    # round so that a gauge, a snapshot and a frame time that differ by rounding are one event
    events = np.unique(np.round(np.concatenate([gauge_times, snap_times, frame_times, [t_end]]), 9))
    # against the rounded t_end too: a t_end of more than 9 decimals rounds up as often as down,
    # and the run must still end at it, not one gauge interval early
    events = events[events <= round(t_end, 9) + 1e-12]
    gauge_set = set(np.round(gauge_times, 9))
    snap_set = set(np.round(snap_times, 9))
    frame_set = set(np.round(frame_times, 9))
    eps = 1e-9
    xmin, xmax, zmin, zmax = sim.bounds.box
    layer = sim.grid.layer
    interval = scene["output"]["checkpoint_interval_s"] if checkpoints is not None else 0.0
    next_checkpoint = interval * (math.floor(s.time / interval + eps) + 1) if interval > 0 else math.inf

    def record(t):
        key = round(t, 9)
        if key in gauge_set:
            x, z = s.x, s.z
            gone = s.kind == KIND_EXCLUDED
            if gone.any():  # out of the simulation: in no gauge's band
                x, z = np.where(gone, np.nan, x), np.where(gone, np.nan, z)
            recorder.sample(t, x, z, s.kind)
        if key in snap_set:
            record_snapshot(sim)
        if key in frame_set:
            record_frame(sim)

    start = wallclock.perf_counter()
    wall_before = sim.wall_time
    progress = _Progress(log, scene["name"], t_end, scene["output"]["progress_interval_s"], s.time, s.step)
    k_event = int(np.searchsorted(events, s.time + eps))  # events still ahead
    if resume is None and events[0] <= eps:
        record(0.0)
        k_event = 1
    contained = np.zeros(len(KIND_NAMES), dtype=np.int64)
    leaving = np.empty(s.n, dtype=np.int64)
    n_excluded = len(sim.excluded["particle"])
    fluid0 = sum(sim.counts[name] for name in EXCLUDED_KINDS)
    full_neighbourhood = SURFACE_COUNT_RATIO * prm.neighbours0  # as the two-criterion surface
    finite, v_max, *_ = fluid_watch(s.x, s.z, s.u, s.w, s.kind, s.n_star, prm.n0, xmin, xmax, zmin, zmax,
                                    sim.grid.x0, sim.grid.z0, prm.d0, layer, contained, leaving)
    try:
        while k_event < len(events):
            t_event = events[k_event]
            dt = step_to_output(min(courant_dt(v_max, prm), stepper.max_dt(s)), t_event - s.time,
                                prm.even_steps_to_output, eps)
            info = stepper.step(s, dt)
            finite, v_max, outside, leaks, ratio = fluid_watch(
                s.x, s.z, s.u, s.w, s.kind, s.n_star, prm.n0, xmin, xmax, zmin, zmax,
                sim.grid.x0, sim.grid.z0, prm.d0, layer, contained, leaving)
            if outside and finite:  # fluid that left the tank: kept, then out of the simulation
                gone = leaving[:outside].copy()
                record_excluded(sim, gone)
                stepper.exclude(s, gone)
                n_excluded += outside
            d = sim.diagnostics
            d["time"].append(s.time)
            d["dt"].append(dt)
            d["v_max"].append(v_max)
            d["iterations"].append(info.iterations)
            d["residual"].append(info.residual)
            d["rows"].append(info.rows)
            d["n_surface"].append(int(np.count_nonzero(s.is_surface & (s.kind != KIND_EXCLUDED))))
            d["n_interior_surface"].append(
                interior_surface_count(s.kind, s.is_surface, stepper.pairs.count, full_neighbourhood))
            d["outside_tank"].append(outside)
            d["wall_leaks"].append(leaks)
            d["pnd_ratio_max"].append(ratio)
            for k, name in enumerate(KIND_NAMES):
                d[f"count_{name}"].append(int(contained[k]))
            lost = excluded_counts(sim) if n_excluded else None
            for name in EXCLUDED_KINDS:
                d[f"excluded_{name}"].append(lost[name] if lost else 0)
            d["lost_volume_m2"].append(lost["lost_volume_m2"] if lost else 0.0)
            _watch(s, sim.bounds, info, finite, v_max, n_excluded / fluid0 if fluid0 else 0.0, leaks, ratio, prm)
            if abs(s.time - t_event) <= eps:
                s.time = float(t_event)
                record(s.time)
                k_event += 1
                if s.time >= next_checkpoint - eps and k_event < len(events):
                    sim.wall_time = wall_before + wallclock.perf_counter() - start
                    checkpoints.save(sim, stepper, datasets(sim), root_attributes(sim))
                    stepper.reset_caches()  # as a stepper resumed here starts: no cached hierarchy
                    next_checkpoint = interval * (math.floor(s.time / interval + eps) + 1)
            progress.update(s, dt)
    finally:
        progress.close()
        sim.wall_time = wall_before + wallclock.perf_counter() - start


def _watch(s: State, b: Bounds, info, finite, v_max, lost_fraction, leaks, ratio, prm: Params) -> None:
    if not finite:
        raise BlowUp(s.step, s.time, "non_finite", "NaN or Inf in fluid positions or velocities")
    if v_max > b.max_speed:
        raise BlowUp(s.step, s.time, "speed", f"v_max = {v_max:.3g} m/s > {b.max_speed:.3g} m/s")
    if leaks:
        raise BlowUp(s.step, s.time, "wall_leak", f"{leaks} fluid particles inside a wall")
    if lost_fraction > b.max_lost_fraction:
        n = int(np.count_nonzero(s.kind == KIND_EXCLUDED))
        raise BlowUp(s.step, s.time, "lost_fraction",
                     f"{n} fluid particles left the tank: {lost_fraction:.3g} of the initial fluid > "
                     f"checks.max_lost_fraction = {b.max_lost_fraction:g}")
    if ratio > b.max_pnd_ratio:
        raise BlowUp(s.step, s.time, "pnd", f"max n*/n0 = {ratio:.3f} > {b.max_pnd_ratio}")
    if not info.converged:
        raise BlowUp(s.step, s.time, "solver",
                     f"PPE residual {info.residual:.2e} > rtol {prm.rtol:.1e} after {info.iterations} iterations")


def failed_path(out: Path) -> Path:
    return out.with_name(out.name.removesuffix(".zarr") + ".failed.zarr")


class EngineFault(RuntimeError):
    """An unexpected error inside the time loop (a bug): reported with its traceback, never
    as bad input."""


def _remove_stale_temporaries(out: Path) -> None:
    """Temporary siblings left by a process killed while writing ``out`` (mps.store)."""
    if out.parent.is_dir():
        for tmp in out.parent.glob(f".{out.name}.tmp-*"):
            shutil.rmtree(tmp, ignore_errors=True)


def run_to_store(scene: dict, out: str | Path, initial: Particles | None = None, log=sys.stderr,
                 checkpoint_dir: str | Path | None = None) -> Simulation:
    """Run a scene and write its store; on a blow-up write ``*.failed.zarr`` and re-raise.

    Checkpoints (``output.checkpoint_interval_s`` > 0) go to ``checkpoint_dir`` (default
    ``OUT.checkpoint/``); a matching checkpoint there is resumed. They are removed once the
    run has ended, complete or failed.
    """
    out = Path(out)
    sim = setup(scene, initial)
    _remove_stale_temporaries(out)
    _remove_stale_temporaries(failed_path(out))
    checkpoints = None
    if scene["output"]["checkpoint_interval_s"] > 0:
        directory = Path(checkpoint_dir) if checkpoint_dir is not None else default_directory(out)
        checkpoints = Checkpoints(directory, fingerprint(scene_json(scene), sim.state), log=log)
    if log is not None:
        c = sim.counts
        print(f"[mps] {scene['name']}: {sum(c.values())} particles ({', '.join(f'{v} {k}' for k, v in c.items())}),"
              f" scheme {sim.params.scheme.name}, solver {sim.params.solver}", file=log, flush=True)
    try:
        try:
            run(sim, log=log, checkpoints=checkpoints)
        except (BlowUp, KeyboardInterrupt):
            raise
        except Exception as err:  # past validation nothing is bad input: an engine fault, not exit 2
            raise EngineFault(f"engine fault at step {sim.state.step}, t = {sim.state.time:.6f} s: "
                              f"{type(err).__name__}: {err}") from err
    except BlowUp as err:
        record_snapshot(sim)  # the last state, for diagnosis only: never complete
        attrs = root_attributes(sim)
        attrs.update(status="failed", failure={"step": err.step, "time": err.time, "cause": err.cause,
                                               "detail": err.detail})
        write_store(failed_path(out), datasets(sim), attrs, complete=False)
        if checkpoints is not None:
            checkpoints.clear()
        raise
    attrs = root_attributes(sim)
    attrs["status"] = "complete"
    if log is not None and sim.excluded["particle"]:
        lost = attrs["excluded"]
        print(f"[mps] {scene['name']}: {len(sim.excluded['particle'])} fluid particles left the tank and were "
              f"excluded ({', '.join(f'{lost[k]} {k}' for k in EXCLUDED_KINDS)}): lost volume "
              f"{lost['lost_volume_m2']:.4g} m^2, {lost['lost_fraction']:.3g} of the initial fluid",
              file=log, flush=True)
    write_store(out, datasets(sim), attrs, complete=True)
    if checkpoints is not None:
        checkpoints.clear()
    return sim
