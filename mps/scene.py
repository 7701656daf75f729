"""Scene files: load, override, validate, resolve defaults.

A scene is plain YAML data checked against ``mps/schemas/scene.schema.yaml`` (JSON Schema
2020-12, unknown keys rejected). :func:`load_scene` returns the *resolved* scene: a plain dict
with every default filled in, which is what a store records in its root attrs, so a run can
be repeated from its output alone.

After the schema: the rules across keys (scheme and its options against :mod:`mps.schemes`,
``solver.method`` against :mod:`mps.solver_names`, radii, ranges, snapshot times), then the
checks against the tank (:mod:`mps.layout_checks`). All of it is plain Python and numpy: no
numba kernel is imported to validate a scene.
"""

from __future__ import annotations

import copy
import difflib
import json
import math
import re
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from mps.errors import SceneError, short_json
from mps.layout_checks import check_against_tank
from mps.schemes import SCHEMES, resolve_scheme
from mps.solver_names import SOLVER_METHODS


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """YAML 1.1 as PyYAML reads it, plus the YAML 1.2 floats without a dot (``1e-6``, ``3E4``),
    which PyYAML reads as strings. LibYAML's parser where PyYAML has it (the same documents,
    several times faster: every workflow job and dry run loads the scenes)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def _load_yaml(text: str) -> Any:
    return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader)


def _schema() -> dict:
    text = resources.files("mps").joinpath("schemas/scene.schema.yaml").read_text()
    return _load_yaml(text)


SCHEMA = _schema()


def _yaml_problem(err: yaml.YAMLError) -> str:
    """A YAML error on one line: the problem and where (PyYAML's own text spans several lines)."""
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None) or str(err).splitlines()[0]
    return f"{problem} at line {mark.line + 1}, column {mark.column + 1}" if mark else problem


def parse_override(item: str) -> tuple[list[str], Any]:
    """``'a.b=1.5'`` -> (['a', 'b'], 1.5); the value is parsed as YAML (numbers, lists, null)."""
    if "=" not in item:
        raise SceneError(f"--set {item!r}: expected key=value, e.g. --set d0=0.004")
    key, _, raw = item.partition("=")
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise SceneError(f"--set {item!r}: empty key")
    if not re.fullmatch(r"[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*", key):
        raise SceneError(f"--set {key!r}: a key is dotted names of letters, digits and '_' (e.g. time.alpha_dt)")
    try:
        value = _load_yaml(raw)
    except yaml.YAMLError as err:
        raise SceneError(f"--set {key}: cannot parse value {raw!r} as YAML: {_yaml_problem(err)}") from None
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


def format_error(err: jsonschema.ValidationError, what: str = "scene") -> str:
    """One line naming the key, the value and what is allowed (``what``: scene or config)."""
    where = _path(err.absolute_path) or "(top level)"
    prefix = "" if where == "(top level)" else f"{where}."
    if err.validator == "additionalProperties" and isinstance(err.instance, dict):
        allowed = list(err.schema.get("properties", {}))
        unknown = sorted(str(k) for k in err.instance if k not in allowed)
        hints = [f"{prefix + k!r} (did you mean {prefix + close[0]!r}?)"
                 if (close := difflib.get_close_matches(k, allowed, 1)) else repr(prefix + k) for k in unknown]
        return (f"{what}: unknown key {', '.join(hints)} under {where}; "
                f"allowed keys: {', '.join(allowed)}")
    if err.validator == "required":
        missing = [k for k in err.validator_value if k not in err.instance]
        return f"{what}: missing key {', '.join(prefix + k for k in missing)} (required under {where}: " \
               f"{', '.join(err.validator_value)})"
    if err.validator in ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum"):
        bound = {"minimum": ">=", "maximum": "<=", "exclusiveMinimum": ">", "exclusiveMaximum": "<"}
        return f"{what} key {where} = {err.instance!r}: must be {bound[err.validator]} {err.validator_value}"
    if err.validator == "oneOf":
        return _format_one_of(err, where, what)
    return f"{what} key {where} = {short_json(err.instance)}: {err.message}"


def _format_one_of(err: jsonschema.ValidationError, where: str, what: str) -> str:
    """The two unions of the schema: ``layout`` (tagged by ``type``) and a fluid region (one shape)."""
    branches = err.validator_value
    tags = [b.get("properties", {}).get("type", {}).get("const") for b in branches]
    inst = err.instance
    if all(tags):  # tagged union: report the errors of the branch the instance names
        tag = inst.get("type") if isinstance(inst, dict) else None
        if tag not in tags:
            if not isinstance(inst, dict):
                return f"{what} key {where} = {short_json(inst)}: must be a mapping with type one of {tags}"
            return f"{what} key {where}.type = {short_json(tag)}: must be one of {tags}"
        branch = branches[tags.index(tag)]
        subs = list(jsonschema.Draft202012Validator(branch).iter_errors(inst))
        if not subs:
            return f"{what} key {where} = {short_json(inst)}: {err.message}"
        sub = min(subs, key=lambda e: [str(p) for p in e.path])
        sub.path.extendleft(reversed(list(err.absolute_path)))
        return format_error(sub, what)
    shapes = [b["required"][0] for b in branches if b.get("required")]
    if shapes and isinstance(inst, dict):
        given = [k for k in shapes if k in inst]
        return (f"{what} key {where}: has {'no shape' if not given else ', '.join(given)}; "
                f"a region needs exactly one of {', '.join(shapes)}")
    return f"{what} key {where} = {short_json(inst)}: must match exactly one of {short_json(branches, 200)}"


def _path(parts) -> str:
    """A dotted key path; a name that is not letters, digits and '_' is shown quoted (repr)."""
    return ".".join(str(p) if re.fullmatch(r"[A-Za-z0-9_]+", str(p)) else repr(str(p)) for p in parts)


def _check_finite(node: Any, path: tuple = (), _open: frozenset = frozenset()) -> None:
    """NaN and infinity pass every JSON Schema bound (comparisons with NaN are false); a YAML
    alias that contains itself (``&a [*a]``) has no end."""
    where = _path(path) or "(top level)"
    if isinstance(node, dict | list):
        if id(node) in _open:
            raise SceneError(f"scene key {where}: a YAML alias that contains itself; must be plain data")
        _open = _open | {id(node)}
        items = node.items() if isinstance(node, dict) else enumerate(node)
        for key, value in items:
            _check_finite(value, (*path, key), _open)
    elif isinstance(node, float) and not math.isfinite(node):
        raise SceneError(f"scene key {where} = {node}: must be a finite number")


def validate_scene(scene: dict) -> dict:
    """Validate ``scene`` and return a resolved copy with defaults filled in."""
    _check_finite(scene)
    validator = jsonschema.Draft202012Validator(SCHEMA)
    errors = sorted(validator.iter_errors(scene), key=lambda e: [str(p) for p in e.absolute_path])
    if errors:
        raise SceneError(format_error(errors[0]))
    resolved = copy.deepcopy(scene)
    _fill_defaults(resolved, SCHEMA)
    errors = list(validator.iter_errors(resolved))
    if errors:  # a default can never be invalid, but say so clearly if it is
        raise SceneError(format_error(errors[0]))
    _check_semantics(resolved)
    return resolved


def _check_semantics(scene: dict) -> None:
    """Cross-key rules that JSON Schema cannot state, then the checks against the tank."""
    if scene["scheme"] not in SCHEMES:
        raise SceneError(f"scene key scheme = {scene['scheme']!r}: must be one of {sorted(SCHEMES)}")
    resolve_scheme(scene["scheme"], scene["scheme_options"])  # raises SceneError on a bad option
    if scene["solver"]["method"] not in SOLVER_METHODS:
        raise SceneError(
            f"scene key solver.method = {scene['solver']['method']!r}: must be one of {sorted(SOLVER_METHODS)}"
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
    t_end = scene["t_end"]
    late = sorted({t for t in scene["output"]["snapshot_times_s"] if t > t_end + 1e-9})
    if late:
        raise SceneError(
            f"scene key output.snapshot_times_s: {short_json(late)} after t_end = {t_end}; every snapshot time must "
            f"be in [0, t_end] (with --set t_end, also --set output.snapshot_times_s=[...])")
    check_against_tank(scene)


def load_scene(path: str | Path, overrides: list[str] | None = None) -> dict:
    """Read a scene YAML file, apply ``--set`` overrides, validate and resolve it."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"scene file {str(path)!r} does not exist")
    try:
        raw = _load_yaml(path.read_text())
    except yaml.YAMLError as err:
        raise SceneError(f"scene file {str(path)!r} is not valid YAML: {_yaml_problem(err)}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise SceneError(f"scene file {str(path)!r} cannot be read: {err}") from None
    if not isinstance(raw, dict):
        raise SceneError(f"scene file {str(path)!r}: top level must be a mapping")
    return validate_scene(apply_overrides(raw, overrides))


def scene_json(scene: dict) -> str:
    """Canonical JSON of a resolved scene (sorted keys), as stored in root attrs."""
    return json.dumps(scene, sort_keys=True, separators=(",", ":"))
