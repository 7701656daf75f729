"""Model: a resolved scene -> frozen parameters of the engine, and the particle state.

Every resolution-dependent constant (radii in metres, n0, lambda0, Laplacian and gradient
coefficients) is derived here from d0 in one place. The engine receives :class:`Params` and
a :class:`State`; it never sees the scene or knows which case it runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mps import KIND_SOLID
from mps.schemes import Scheme, resolve_scheme
from mps.weight import lattice_constants

D0_DIM = 2  # number of space dimensions D0 of eqs. (5) and (7)


@dataclass(frozen=True)
class Params:
    d0: float
    gravity: float  # |g| [m/s^2], acting along -z
    rho_liquid: float
    rho_solid: float
    nu: float  # kinematic viscosity of the liquid [m^2/s]
    re_pnd: float  # [m]
    re_lap: float  # [m]
    n0: float  # PND of an interior lattice site, re_pnd (eq. 10)
    lambda0: float  # eq. (8), re_pnd
    neighbours0: int  # lattice neighbours within re_pnd
    n0_lap: float  # same sums for re_lap (viscosity, concentration)
    lambda0_lap: float
    alpha_dt: float
    dt_max: float
    even_steps_to_output: bool  # time.steps_to_output = even (mps.model.step_to_output)
    beta: float
    solver: str
    rtol: float
    max_iterations: int
    amg_reuse_steps: int
    amg_refresh: bool
    scheme: Scheme
    has_solid: bool
    has_viscosity: bool

    @property
    def lap_coef_pnd(self) -> float:
        """2 D0 / (lambda0 n0) of eq. (7) for the PPE (re_pnd)."""
        return 2.0 * D0_DIM / (self.lambda0 * self.n0)

    @property
    def lap_coef_visc(self) -> float:
        """2 D0 / (lambda0 n0) of eq. (7) for viscosity (re_lap)."""
        return 2.0 * D0_DIM / (self.lambda0_lap * self.n0_lap)

    @property
    def grad_coef(self) -> float:
        """D0 / n0 of eq. (5)."""
        return D0_DIM / self.n0

    @property
    def re_max(self) -> float:
        """Largest radius any active term uses [m]."""
        return self.re_lap if (self.has_viscosity or self.has_solid) else self.re_pnd


def params_from_scene(scene: dict, kinds: np.ndarray) -> Params:
    d0 = scene["d0"]
    k = scene["kernel"]
    pnd = lattice_constants(k["re_pnd"], d0)
    lap = lattice_constants(k["re_lap"], d0)
    phys = scene["physics"]
    return Params(
        d0=d0,
        gravity=phys["gravity_m_s2"],
        rho_liquid=phys["liquid"]["density_kg_m3"],
        rho_solid=phys["solid"]["density_kg_m3"],
        nu=phys["liquid"]["kinematic_viscosity_m2_s"],
        re_pnd=pnd.re,
        re_lap=lap.re,
        n0=pnd.n0,
        lambda0=pnd.lambda0,
        neighbours0=pnd.neighbours0,
        n0_lap=lap.n0,
        lambda0_lap=lap.lambda0,
        alpha_dt=scene["time"]["alpha_dt"],
        dt_max=scene["time"]["dt_max_s"],
        even_steps_to_output=scene["time"]["steps_to_output"] == "even",
        beta=scene["free_surface"]["beta"],
        solver=scene["solver"]["method"],
        rtol=scene["solver"]["rtol"],
        max_iterations=scene["solver"]["max_iterations"],
        amg_reuse_steps=scene["solver"]["amg_reuse_steps"],
        amg_refresh=scene["solver"]["amg_refresh"],
        scheme=resolve_scheme(scene["scheme"], scene["scheme_options"]),
        has_solid=bool(np.any(kinds == KIND_SOLID)),
        has_viscosity=phys["liquid"]["kinematic_viscosity_m2_s"] > 0.0,
    )


def re_max_of_scene(scene: dict) -> float:
    """Largest radius (in d0) the scene's active terms need, before particles exist."""
    k = scene["kernel"]
    has_solid = any(r["phase"] == "solid" for r in scene["fluid"])
    viscous = scene["physics"]["liquid"]["kinematic_viscosity_m2_s"] > 0.0
    return k["re_lap"] if (viscous or has_solid) else k["re_pnd"]


@dataclass
class State:
    """Struct-of-arrays particle state plus per-step work arrays."""

    x: np.ndarray
    z: np.ndarray
    u: np.ndarray
    w: np.ndarray
    p: np.ndarray
    kind: np.ndarray  # int8, mps.KIND_*
    rho: np.ndarray  # density of each particle (walls: liquid density)
    nu: np.ndarray  # kinematic viscosity of each particle (eq. 12 where solid is present)
    n_star: np.ndarray  # PND after the explicit stage
    is_surface: np.ndarray  # eq. (15) flag of the last step
    source: np.ndarray  # PPE right-hand side per particle (mps.terms.source)
    div_u: np.ndarray  # <div u*> (mixed source only)
    ax: np.ndarray  # work: acceleration x
    az: np.ndarray  # work: acceleration z
    time: float = 0.0
    step: int = 0

    @property
    def n(self) -> int:
        return len(self.x)

    @property
    def fluid(self) -> np.ndarray:
        return self.kind <= KIND_SOLID


def make_state(particles, params: Params) -> State:
    n = len(particles.x)
    kind = particles.kind.astype(np.int8)
    rho = np.where(kind == KIND_SOLID, params.rho_solid, params.rho_liquid).astype(float)
    nu = np.full(n, params.nu)
    return State(
        x=particles.x.astype(float).copy(),
        z=particles.z.astype(float).copy(),
        u=particles.u.astype(float).copy(),
        w=particles.w.astype(float).copy(),
        p=np.zeros(n),
        kind=kind,
        rho=rho,
        nu=nu,
        n_star=np.zeros(n),
        is_surface=np.zeros(n, dtype=np.bool_),
        source=np.zeros(n),
        div_u=np.zeros(n),
        ax=np.zeros(n),
        az=np.zeros(n),
    )


def courant_dt(v_max: float, params: Params) -> float:
    """eq. (4): dt = min(alpha_dt d0 / v_max, dt_max)."""
    if v_max <= 0.0 or not math.isfinite(v_max):
        return params.dt_max
    return min(params.alpha_dt * params.d0 / v_max, params.dt_max)


def step_to_output(dt: float, remaining: float, even: bool, eps: float = 1e-9) -> float:
    """The step to take when ``remaining`` seconds are left to the next output time and eq. (4)
    allows ``dt``; the output time is always met exactly.

    ``halve``: dt itself; the time left when it is at most dt; half the time left when it is
    under 1.5 dt (no sliver of a step). The last one or two steps before every output are then
    0.5-1 dt, and a state recorded there follows a shortened step: a pressure that answers the
    change of step (the PND source goes as 1/dt^2, the PND relaxation of HS/ECS as 1/dt) is
    sampled off its running value (docs/notes/enhanced_scheme.md §1).

    ``even``: the time left split into the fewest equal steps no longer than dt, so the steps
    up to an output change only with eq. (4) itself. A time left of n dt to within ``eps`` is
    n steps of dt, the last one the time left, as ``halve`` takes them (a fixed step that
    divides the output interval gives the same bits in both modes)."""
    if dt >= remaining - eps:
        return remaining
    if even:
        if abs(remaining - round(remaining / dt) * dt) <= eps:
            return dt
        return remaining / math.ceil(remaining / dt)
    if 1.5 * dt > remaining:
        return 0.5 * remaining
    return dt

