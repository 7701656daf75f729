"""Named schemes: a scheme is a named set of choices of terms, resolved once in Python.

``paper``: the model of Gotoh, Sakai & Hayashi as docs/model.md §3-4 states it - standard
MPS (Koshizuka & Oka 1996) with one unified pressure for both phases. Where the paper leaves
a choice open it follows Koshizuka & Oka (1996) and the Koshizuka-lab reference code:

* p_i' of eq. (5) is the neighbourhood minimum (repulsive-only gradient);
* negative pressures are clamped to zero after the solve;
* the PND source is relaxed, gamma_r = 0.2, and the collision model (0.5 d0, e = 0.2) acts
  after the explicit stage.

Measured on the still tank (config/scenes/hydrostatic.yaml, d0 = 0.01, mean of the lowest
row over the last second): with the source as printed (gamma_r = 1) the mean bottom pressure
was 0.88 rho g h with 75% noise, and without the clamp the tank blew up; with gamma_r = 0.2 the
mean is 1.02 with 12% noise. Each choice is one field below, switchable per scene.

``stabilized``: ``paper`` with two cheap published fixes of the standard method's pressure noise:

* mixed source term, velocity divergence + gamma (n* - n0)/n0 with gamma = 0.05 (Tanaka &
  Masunaga 2010, J. Comput. Phys. 229, 4279), so no relaxation of the PND source;
* two-criterion free surface: low PND and fewer than 0.85 N0 neighbours (cf. Tanaka &
  Masunaga 2010), so interior particles in a disordered patch are not set to p = 0.

Measured on the still tank (same protocol as above): mean 1.04 rho g h, noise 12%; with
gamma = 0.01 the mean was 1.07 and the noise 18%.

=====================  =====================================================================
field                  meaning (allowed values)
=====================  =====================================================================
gradient_reference     p_i' of eq. (5): ``neighbour_min`` (Koshizuka & Oka 1996) | ``own``
gradient_density       1/rho in eq. (5): ``own`` (1/rho_i, as printed) | ``pairwise``
source_term            ``pnd`` (standard) | ``mixed`` (Tanaka & Masunaga 2010)
source_relaxation      gamma_r of the ``pnd`` source, in (0, 1]
mixed_gamma            gamma of the ``mixed`` source, in (0, 1]
surface                ``pnd`` eq. (15) | ``pnd_and_count`` (two criteria) | ``pnd_count_offset``
                       (and a one-sided neighbourhood, mps.terms.surface)
negative_pressure      ``keep`` (as solved) | ``clamp`` (p = max(p, 0))
ppe_radius             radius of the PPE Laplacian: ``pnd`` (2.1 d0, paper) | ``lap`` (3.1 d0)
collision              ``none`` | ``koshizuka`` (reference-code collision model) | ``ds``
                       (dynamic stabilization, Tsuruta, Khayyer & Gotoh 2013)
ds_distance            d_DS / d0 of ``ds``, in (0, 1]
particle_shifting      ``none`` | ``ops`` (shifting with the free-surface treatment of Khayyer,
                       Gotoh & Shimizu 2017; mps.terms.shifting), with or without ``collision``
shifting_coefficient   A of the ``ops`` shift dr = -A d0 |u| dt grad C, in (0, 100]
gradient_form          ``koshizuka`` (eq. 5 with p_i') | ``cmps`` (Khayyer & Gotoh 2008)
correction_min_det     det(M_i) / det(I/D0) below which ``matrix`` is not applied, (0, 1]
cmps_reference         p^ of ``cmps``: ``neighbour_min`` (as printed) | ``zero``
cmps_dummy             dummy partners of ``cmps``: ``skip`` | ``hydrostatic`` (p_i + rho_i g dz)
pressure_courant       C_p of the step limit of ``cmps`` with p^ = 0 (mps.step.Stepper.max_dt), (0, 1]
hs_pnd_term            PND restoring term of ``hs``/``ecs``: ``none`` | ``relaxation``
pnd_relaxation_time    tau of ``relaxation`` in sqrt(d0/g), in (0, 100]
gradient_correction    ``none`` | ``matrix`` (corrective matrix, Khayyer & Gotoh 2011; with
                       ``koshizuka`` it applies to eq. 5 with p_i' = neighbourhood minimum)
ppe_laplacian          ``standard`` (eq. 7) | ``hl`` (Khayyer & Gotoh 2010; on re_pnd)
=====================  =====================================================================

``source_term`` further allows ``hs`` (Khayyer & Gotoh 2009) and ``ecs`` (HS with the error
compensation of Khayyer & Gotoh 2011).

``enhanced``: the corrections of the Gotoh-Khayyer group together, each one field so that an
ablation can switch it back (:mod:`mps.terms.cmps`, :mod:`mps.terms.higher_order`,
:mod:`mps.terms.stabilization`; docs/notes/enhanced_scheme.md has the formulas and the
measurements): eq. (5) with the corrective matrix of Khayyer & Gotoh (2011), HL Laplacian, HS
source with ECS and a PND relaxation, DS instead of the collision model, the two-criterion
surface. The momentum-conserving CMPS gradient is ``gradient_form: cmps``; it is not the
default because with p^ = 0 (the form that is exact on linear fields) it behaves as an elastic
lattice: it holds the still tank and the two-layer tank best of all, but the long wave leaves a
fast precursor (front 1.18-1.44 sqrt(g(h+a))) and the crest at 2 m falls to a third.

A scene picks a scheme by name (``scheme: paper``) and may override single fields with
``scheme_options`` (for instance ``scheme_options: {gradient_reference: own}``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from mps.errors import SceneError

ALLOWED = {
    "gradient_reference": ("neighbour_min", "own"),
    "gradient_density": ("own", "pairwise"),
    "source_term": ("pnd", "mixed", "hs", "ecs"),
    "surface": ("pnd", "pnd_and_count", "pnd_count_offset"),
    "negative_pressure": ("keep", "clamp"),
    "ppe_radius": ("pnd", "lap"),
    "collision": ("none", "koshizuka", "ds"),
    "particle_shifting": ("none", "ops"),
    "gradient_form": ("koshizuka", "cmps"),
    "gradient_correction": ("none", "matrix"),
    "cmps_reference": ("neighbour_min", "zero"),
    "cmps_dummy": ("skip", "hydrostatic"),
    "hs_pnd_term": ("none", "relaxation"),
    "ppe_laplacian": ("standard", "hl"),
}
NUMERIC = {"source_relaxation": (0.0, 1.0), "mixed_gamma": (0.0, 1.0), "ds_distance": (0.0, 1.0),
           "pnd_relaxation_time": (0.0, 100.0), "pressure_courant": (0.0, 1.0),
           "correction_min_det": (0.0, 1.0), "shifting_coefficient": (0.0, 100.0)}

SURFACE_COUNT_RATIO = 0.85  # the two-criterion surface needs fewer than this * N0 neighbours
SURFACE_OFFSET_D0 = 0.2  # ``pnd_count_offset``: |sum_j w_ij r_ij| >= this * d0 * sum_j w_ij as well


@dataclass(frozen=True)
class Scheme:
    name: str
    gradient_reference: str = "neighbour_min"
    gradient_density: str = "own"
    source_term: str = "pnd"
    source_relaxation: float = 0.2
    mixed_gamma: float = 0.05
    surface: str = "pnd"
    negative_pressure: str = "clamp"
    ppe_radius: str = "pnd"
    collision: str = "koshizuka"
    ds_distance: float = 0.5
    particle_shifting: str = "none"
    shifting_coefficient: float = 2.0
    gradient_form: str = "koshizuka"
    gradient_correction: str = "none"
    cmps_reference: str = "zero"
    cmps_dummy: str = "hydrostatic"
    hs_pnd_term: str = "relaxation"
    pnd_relaxation_time: float = 1.0
    pressure_courant: float = 0.25
    correction_min_det: float = 0.9
    ppe_laplacian: str = "standard"


SCHEMES: dict[str, Scheme] = {
    "paper": Scheme(name="paper"),
    "stabilized": Scheme(name="stabilized", source_term="mixed", surface="pnd_and_count"),
    "enhanced": Scheme(name="enhanced", gradient_correction="matrix", ppe_laplacian="hl", source_term="ecs",
                       collision="ds", ds_distance=0.6, surface="pnd_and_count"),
}


def resolve_scheme(name: str, options: dict | None = None) -> Scheme:
    """The scheme ``name`` with the fields of ``options`` replaced; :class:`SceneError` names a bad
    name, an unknown option or a value outside its allowed set or range."""
    if name not in SCHEMES:
        raise SceneError(f"scene key scheme = {name!r}: must be one of {sorted(SCHEMES)}")
    scheme = SCHEMES[name]
    for key, value in (options or {}).items():
        if key in NUMERIC:
            lo, hi = NUMERIC[key]
            if isinstance(value, bool) or not isinstance(value, int | float) or not lo < value <= hi:
                raise SceneError(f"scene key scheme_options.{key} = {value!r}: must be in ({lo}, {hi}]")
            continue
        if key not in ALLOWED:
            allowed = sorted(ALLOWED) + sorted(NUMERIC)
            raise SceneError(f"scene key scheme_options.{key}: unknown option; allowed: {allowed}")
        if value not in ALLOWED[key]:
            raise SceneError(
                f"scene key scheme_options.{key} = {value!r}: must be one of {list(ALLOWED[key])}")
    return dataclasses.replace(scheme, **(options or {}))
