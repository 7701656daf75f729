"""Progress of a run: a tqdm bar on a terminal, plain lines in logs (Snakemake)."""

from __future__ import annotations

import io

from mps.run import run, setup
from mps.scene import load_scene
from tests.conftest import scene_path

SETS = ["d0=0.02", "t_end=0.05", "output.snapshot_times_s=[]"]


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def _run(log, extra=()):
    sim = setup(load_scene(scene_path("dam_break"), SETS + list(extra)))
    run(sim, log=log)
    return sim


def test_log_file_gets_plain_progress_lines():
    log = io.StringIO()
    sim = _run(log, ["output.progress_interval_s=0"])  # a line after every step
    lines = [ln for ln in log.getvalue().splitlines() if ln.startswith("[mps] dam_break: t = ")]
    assert len(lines) == sim.state.step
    assert "steps/s" in lines[-1] and "ETA" in lines[-1] and "/ 0.050 s" in lines[-1]
    assert "\r" not in log.getvalue()


def test_terminal_gets_a_bar_with_simulated_time_rate_and_eta():
    term = _Terminal()
    sim = _run(term)
    text = term.getvalue()
    assert "\r" in text  # redrawn in place
    last = text.split("\r")[-1]
    assert "t = 0.050/0.050 s" in last and f"step {sim.state.step}" in last and "steps/s" in last
    assert "<" in last  # elapsed<remaining (ETA)
    assert "[mps] dam_break: t = " not in text  # no plain lines on a terminal


def test_a_t_end_of_many_decimals_is_reached():
    """A t_end that is no whole number of nanoseconds (it rounds up to the next one) still ends
    the run at t_end, not at the gauge time before it."""
    t_end = 0.0473456789012
    sim = _run(None, [f"t_end={t_end}", "gauges.interval_s=0.01"])
    assert abs(sim.state.time - t_end) < 1e-9
    assert round(t_end, 9) > t_end  # the case the rounding has to cover
