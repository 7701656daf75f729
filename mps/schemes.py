"""Named schemes: a scheme is a named set of choices of terms, resolved once in Python.

``paper`` is the model of Gotoh, Sakai & Hayashi as ``SPEC.md`` section 1 fixes it:
standard MPS (Koshizuka & Oka 1996) with a unified pressure for both phases.

=====================  =====================================================================
field                  meaning (allowed values)
=====================  =====================================================================
gradient_reference     p_i' of eq. (5): ``neighbour_min`` (Koshizuka & Oka 1996) or ``own``
source_term            PPE source: ``pnd`` = -(1/dt^2)(n* - n0)/n0 (standard MPS)
surface                free-surface test: ``pnd`` = eq. (15), n* < beta n0
negative_pressure      ``keep`` (as solved) or ``clamp`` (p = max(p, 0), as in many MPS codes)
=====================  =====================================================================

A scene picks a scheme by name (``scheme: paper``) and may override single fields with
``scheme_options`` (for instance ``scheme_options: {gradient_reference: own}``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

ALLOWED = {
    "gradient_reference": ("neighbour_min", "own"),
    "source_term": ("pnd",),
    "surface": ("pnd",),
    "negative_pressure": ("keep", "clamp"),
    "ppe_radius": ("pnd", "lap"),
    "collision": ("none", "koshizuka"),
    "gradient_density": ("own", "pairwise"),
}
NUMERIC = {"source_relaxation": (0.0, 1.0)}


@dataclass(frozen=True)
class Scheme:
    name: str
    gradient_reference: str = "neighbour_min"
    source_term: str = "pnd"
    surface: str = "pnd"
    negative_pressure: str = "clamp"
    ppe_radius: str = "pnd"
    collision: str = "koshizuka"
    gradient_density: str = "own"
    source_relaxation: float = 0.2


SCHEMES: dict[str, Scheme] = {
    "paper": Scheme(name="paper"),
}


def resolve_scheme(name: str, options: dict | None = None) -> Scheme:
    from mps.scene import SceneError

    if name not in SCHEMES:
        raise SceneError(f"scene key scheme = {name!r}: must be one of {sorted(SCHEMES)}")
    scheme = SCHEMES[name]
    for key, value in (options or {}).items():
        if key in NUMERIC:
            lo, hi = NUMERIC[key]
            if not isinstance(value, int | float) or not lo < value <= hi:
                raise SceneError(f"scene key scheme_options.{key} = {value!r}: must be in ({lo}, {hi}]")
            continue
        if key not in ALLOWED:
            raise SceneError(
                f"scene key scheme_options.{key}: unknown option; allowed: {sorted(ALLOWED) + sorted(NUMERIC)}")
        if value not in ALLOWED[key]:
            raise SceneError(f"scene key scheme_options.{key} = {value!r}: must be one of {list(ALLOWED[key])}")
    return dataclasses.replace(scheme, **(options or {}))
