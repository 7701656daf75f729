"""How a step lands on the next output time (``time.steps_to_output``, mps.model.step_to_output)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mps.model import step_to_output
from tests.conftest import simulate


def _steps(dt: float, remaining: float, even: bool) -> list[float]:
    """The steps from one output time to the next at a constant eq. (4) step ``dt``, as
    mps.run takes them (the time left recomputed after every step)."""
    steps, t = [], 0.0
    while remaining - t > 1e-9:
        steps.append(step_to_output(dt, remaining - t, even))
        t += steps[-1]
    return steps


def test_halve_shortens_the_last_one_or_two_steps():
    assert _steps(1.0, 4.0, False) == [1.0] * 4
    assert _steps(1.0, 3.7, False) == pytest.approx([1.0, 1.0, 1.0, 0.7])
    assert _steps(1.0, 3.2, False) == pytest.approx([1.0, 1.0, 0.6, 0.6])


@given(dt=st.floats(1e-5, 1.0), intervals=st.floats(0.01, 200.0))
def test_even_steps_are_equal_no_longer_than_dt_and_land_on_the_output(dt, intervals):
    remaining = dt * intervals
    steps = _steps(dt, remaining, True)
    assert len(steps) in (math.floor(intervals), math.ceil(intervals))  # floor: within 1e-9 s of n dt
    assert max(steps) <= dt + 1e-9
    assert max(steps) - min(steps) <= 1e-9 * dt + 2e-9
    assert math.fsum(steps) == pytest.approx(remaining, rel=1e-12)


def test_even_keeps_a_whole_number_of_steps_of_dt_itself():
    """A time left of n dt (to rounding, 1e-9 s) is n steps of dt, not n + 1 shorter ones, and
    the same steps as ``halve`` takes, bit for bit."""
    for dt, remaining in ((0.3, 0.9), (0.002, 0.02), (0.001, 0.02 * (1 + 1e-12)), (0.001, 0.02 * (1 - 1e-12))):
        assert len(_steps(dt, remaining, True)) == round(remaining / dt)
        assert _steps(dt, remaining, True) == _steps(dt, remaining, False)


def test_a_run_with_even_steps_records_every_gauge_time_and_steps_evenly_between_them():
    sim = simulate("hydrostatic", ["d0=0.02", "t_end=0.1", "time.steps_to_output=even", "time.dt_max_s=0.003",
                                   "gauges.interval_s=0.01", "output.snapshot_times_s=[0.0, 0.1]"])
    times = np.asarray(sim.recorder.times)
    assert times == pytest.approx(np.round(np.arange(11) * 0.01, 9), abs=1e-12)
    dt = np.asarray(sim.diagnostics["dt"])
    assert len(dt) == 40  # 4 steps of 2.5 ms per 10 ms (eq. 4 at rest: dt_max = 3 ms)
    assert dt == pytest.approx(0.0025, rel=1e-9)
