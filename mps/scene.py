"""Scene files: load, override, validate, resolve defaults.

A scene is plain YAML data checked against ``mps/schemas/scene.schema.yaml`` (JSON Schema
2020-12, unknown keys rejected). :func:`load_scene` returns the *resolved* scene: a plain dict
with every default filled in, which is what a store records in its root attrs, so a run can
be repeated from its output alone.
"""

from __future__ import annotations

import copy
import json
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema
import yaml


class SceneError(ValueError):
    """Bad scene input: the message names the key, the value and what is allowed."""


def _schema() -> dict:
    text = resources.files("mps").joinpath("schemas/scene.schema.yaml").read_text()
    return yaml.safe_load(text)


SCHEMA = _schema()


def parse_override(item: str) -> tuple[list[str], Any]:
    """``'a.b=1.5'`` -> (['a', 'b'], 1.5); the value is parsed as YAML (numbers, lists, null)."""
    if "=" not in item:
        raise SceneError(f"--set {item!r}: expected key=value, e.g. --set d0=0.004")
    key, _, raw = item.partition("=")
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise SceneError(f"--set {item!r}: empty key")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as err:
        raise SceneError(f"--set {key}: cannot parse value {raw!r}: {err}") from None
    return key.split("."), value


def apply_overrides(scene: dict, overrides: list[str] | None) -> dict:
    """Apply dotted ``key=value`` overrides to a copy of ``scene``.

    A numeric path element indexes a list (``fluid.0.phase=solid``).
    """
    scene = copy.deepcopy(scene)
    for item in overrides or []:
        path, value = parse_override(item)
        node: Any = scene
        for depth, part in enumerate(path[:-1]):
            if isinstance(node, list):
                node = node[_list_index(node, part, path, depth)]
            else:
                node = node.setdefault(part, {})
            if not isinstance(node, dict | list):
                raise SceneError(f"--set {'.'.join(path)}: {'.'.join(path[:depth + 1])} is not a mapping")
        last = path[-1]
        if isinstance(node, list):
            node[_list_index(node, last, path, len(path) - 1)] = value
        else:
            node[last] = value
    return scene


def _list_index(node: list, part: str, path: list[str], depth: int) -> int:
    if not part.isdigit() or int(part) >= len(node):
        raise SceneError(
            f"--set {'.'.join(path)}: {'.'.join(path[:depth + 1])} must index a list of {len(node)} items"
        )
    return int(part)


def _fill_defaults(instance: Any, schema: dict) -> None:
    """Fill ``default`` values of ``properties`` recursively (JSON Schema does not)."""
    if not isinstance(instance, dict):
        if isinstance(instance, list) and "items" in schema:
            for item in instance:
                _fill_defaults(item, schema["items"])
        return
    if "oneOf" in schema and "properties" not in schema:
        # tagged union (layout): the branch whose `type` const matches the instance
        for branch in schema["oneOf"]:
            tag = branch.get("properties", {}).get("type", {}).get("const")
            if tag is not None and instance.get("type") == tag:
                _fill_defaults(instance, branch)
        return
    for key, sub in schema.get("properties", {}).items():
        if key not in instance and "default" in sub:
            instance[key] = copy.deepcopy(sub["default"])
        if key in instance:
            _fill_defaults(instance[key], sub)


def _format_error(err: jsonschema.ValidationError) -> str:
    where = ".".join(str(p) for p in err.absolute_path) or "(top level)"
    if err.validator == "additionalProperties":
        return f"scene: unknown key under {where}: {err.message}"
    if err.validator in ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum"):
        bound = {"minimum": ">=", "maximum": "<=", "exclusiveMinimum": ">", "exclusiveMaximum": "<"}
        return f"scene key {where} = {err.instance!r}: must be {bound[err.validator]} {err.validator_value}"
    if err.validator == "oneOf" and err.context:
        best = min(err.context, key=lambda e: len(list(e.absolute_path)))
        return f"scene key {where}: {best.message}"
    return f"scene key {where} = {json.dumps(err.instance)[:80]}: {err.message}"


def validate_scene(scene: dict) -> dict:
    """Validate ``scene`` and return a resolved copy with defaults filled in."""
    validator = jsonschema.Draft202012Validator(SCHEMA)
    errors = sorted(validator.iter_errors(scene), key=lambda e: list(e.absolute_path))
    if errors:
        raise SceneError(_format_error(errors[0]))
    resolved = copy.deepcopy(scene)
    _fill_defaults(resolved, SCHEMA)
    errors = list(validator.iter_errors(resolved))
    if errors:  # a default can never be invalid, but say so clearly if it is
        raise SceneError(_format_error(errors[0]))
    _check_semantics(resolved)
    return resolved


def _check_semantics(scene: dict) -> None:
    """Cross-key rules that JSON Schema cannot state."""
    from mps.pressure import SOLVERS
    from mps.schemes import SCHEMES

    if scene["scheme"] not in SCHEMES:
        raise SceneError(f"scene key scheme = {scene['scheme']!r}: must be one of {sorted(SCHEMES)}")
    from mps.schemes import resolve_scheme

    resolve_scheme(scene["scheme"], scene["scheme_options"])  # raises SceneError on a bad option
    if scene["solver"]["method"] not in SOLVERS:
        raise SceneError(
            f"scene key solver.method = {scene['solver']['method']!r}: must be one of {sorted(SOLVERS)}"
        )
    kernel = scene["kernel"]
    if kernel["re_lap"] < kernel["re_pnd"]:
        raise SceneError(
            f"scene key kernel.re_lap = {kernel['re_lap']}: must be >= kernel.re_pnd = {kernel['re_pnd']}"
        )
    for i, region in enumerate(scene["fluid"]):
        for shape in ("rectangle", "above_bed"):
            if shape in region:
                lo, hi = region[shape]["x_m"]
                if not lo < hi:
                    raise SceneError(f"scene key fluid.{i}.{shape}.x_m = {[lo, hi]}: must be increasing")
        if "rectangle" in region:
            lo, hi = region["rectangle"]["z_m"]
            if not lo < hi:
                raise SceneError(f"scene key fluid.{i}.rectangle.z_m = {[lo, hi]}: must be increasing")


def load_scene(path: str | Path, overrides: list[str] | None = None) -> dict:
    """Read a scene YAML file, apply ``--set`` overrides, validate and resolve it."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"scene file {str(path)!r} does not exist")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise SceneError(f"scene file {str(path)!r} is not valid YAML: {err}") from None
    if not isinstance(raw, dict):
        raise SceneError(f"scene file {str(path)!r}: top level must be a mapping")
    return validate_scene(apply_overrides(raw, overrides))


def scene_json(scene: dict) -> str:
    """Canonical JSON of a resolved scene (sorted keys), as stored in root attrs."""
    return json.dumps(scene, sort_keys=True, separators=(",", ":"))
