"""Bad input stops before any compute: exit 2, one line naming the key, the value and what is
allowed, no traceback, nothing written.

(a) a corpus of bad scene files (tests/data/bad_scenes/*.yaml, each with a first line
    ``# expect: part | part ...`` of what the message must contain) and a table of ``--set``
    overrides on the real scenes, through ``mps.cli.main`` in-process (``run`` and ``build``);
(b) hypothesis-generated bad scenes: random mutations of random keys of the real scenes and
    random unknown keys; whatever the scene loader rejects, the CLI rejects the same way.

The corpus of bad pipeline configs (``snakemake -n``) is tests/integration/test_bad_config.py.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mps.cli import main
from mps.errors import SceneError
from mps.scene import load_scene, parse_override, validate_scene
from tests.conftest import REPO, SCENES, scene_path

BAD_SCENES = sorted((REPO / "tests/data/bad_scenes").glob("*.yaml"))
REAL_SCENES = sorted(SCENES.glob("*.yaml"))


def _expected(path: Path) -> list[str]:
    first = path.read_text().splitlines()[0]
    assert first.startswith("# expect: "), f"{path.name}: first line must be '# expect: ...'"
    return [part.strip() for part in first.removeprefix("# expect: ").split("|")]


def _rejects(capsys, tmp_path: Path, argv: list[str]) -> str:
    """Run the CLI in-process into an empty tmp_path; assert exit 2, one line on stderr, no
    traceback, nothing written (no store, no temporary sibling, no parent directory)."""
    out = tmp_path / "out" / "run.zarr"
    capsys.readouterr()
    rc = main([*argv, "--out", str(out)])
    captured = capsys.readouterr()
    lines = [ln for ln in captured.err.splitlines() if ln.strip()]
    assert rc == 2, captured.err
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err + captured.out
    assert lines[0].startswith("mps: error: ")
    assert list(tmp_path.iterdir()) == [], sorted(p.name for p in tmp_path.rglob("*"))
    return lines[0]


# --------------------------------------------------------------------------------------------- (a) corpus


def test_corpus_covers_every_kind_of_bad_input():
    names = {p.stem for p in BAD_SCENES}
    for needed in ("missing_d0", "typo_top_level", "typo_nested", "d0_zero", "t_end_zero", "d0_too_coarse_column",
                   "beta_one", "beta_zero", "gauge_beyond_far_wall", "deposit_in_landward_wall", "column_in_left_wall",
                   "liquid_density_zero", "solid_density_negative", "unknown_scheme", "unknown_solver",
                   "snapshot_after_t_end"):
        assert needed in names, needed


@pytest.mark.parametrize("command", ["run", "build"])
@pytest.mark.parametrize("path", BAD_SCENES, ids=[p.stem for p in BAD_SCENES])
def test_bad_scene_file_exits_2_naming_key_and_value(capsys, tmp_path, path, command):
    line = _rejects(capsys, tmp_path, [command, str(path)])
    for part in _expected(path):
        assert part in line, f"{path.name}: {part!r} not in {line!r}"


# (scene, override, parts of the message): each a kind of bad input on a real scene
OVERRIDES = [
    ("dam_break", "d0=0", ["d0 = 0", "> 0.0005"]),
    ("dam_break", "d0=-0.004", ["d0 = -0.004", "> 0.0005"]),
    ("landslide", "t_end=0", ["t_end = 0", "> 0"]),
    ("hydrostatic", "t_end=-1", ["t_end = -1", "> 0"]),
    ("hydrostatic", "d0=0.08", ["d0 = 0.08", "too coarse", "fluid.0.below_level.level_m", "d0 <= 0.05"]),
    ("long_wave", "d0=0.1", ["d0 = 0.1", "too coarse"]),
    ("dam_break", "free_surface.beta=1.0", ["free_surface.beta = 1.0", "< 1"]),
    ("dam_break", "free_surface.beta=-0.2", ["free_surface.beta = -0.2", "> 0"]),
    ("two_layer", "gauges.x_m=[0.5]", ["gauges.x_m.0 = 0.5", "outside the tank", "(0, 0.4)"]),
    ("landslide", "gauges.x_m=[1.0, 6.5]", ["gauges.x_m.1 = 6.5", "outside the tank"]),
    ("landslide", "gauges.origin=toe", []),  # valid: checked below, the toe is an origin of sloped_beach
    ("landslide", "fluid.0.above_bed.x_m=[-1.6,-1.4]", ["fluid.0.above_bed.x_m = [-1.6, -1.4]", "end wall"]),
    ("long_wave", "fluid.0.rectangle.x_m=[-0.1,0.3]", ["fluid.0.rectangle", "(-0.1, 0.0)", "wall"]),
    ("long_wave", "fluid.0.rectangle.x_m=[2.9,3.2]", ["fluid.0.rectangle", "(3.2, 0.0)", "wall"]),
    ("two_layer", "physics.solid.density_kg_m3=0", ["physics.solid.density_kg_m3 = 0", "> 0"]),
    ("landslide", "physics.liquid.density_kg_m3=-1", ["physics.liquid.density_kg_m3 = -1", "> 0"]),
    ("dam_break", "scheme=stabilised", ["scheme = 'stabilised'", "stabilized"]),
    ("dam_break", "solver.method=gmres", ["solver.method = 'gmres'", "sa_cg"]),
    ("dam_break", "t_end=0.25", ["output.snapshot_times_s", "[0.3, 0.4]", "t_end = 0.25"]),
    ("landslide", "output.snapshot_times_s=[0.0, 3.5]", ["output.snapshot_times_s", "[3.5]", "t_end = 3.0"]),
    ("dam_break", "t_ned=0.5", ["'t_ned'", "did you mean 't_end'"]),
    ("dam_break", "gauges.orign=left_wall", ["'gauges.orign'", "did you mean 'gauges.origin'"]),
    ("dam_break", "d0=.inf", ["d0 = inf", "finite"]),
    ("dam_break", "gauges.x_m=[.nan]", ["gauges.x_m.0 = nan", "finite"]),
    ("dam_break", "t_end=[0.5", ["--set t_end", "cannot parse", "[0.5"]),
    ("dam_break", "d0", ["--set 'd0'", "key=value"]),
    ("dam_break", "fluid.3.phase=solid", ["fluid.3", "list of 1"]),
    ("dam_break", "gauges.x_m=&a [*a]", ["gauges.x_m", "alias that contains itself"]),
    ("dam_break", "time.alpha dt=0.2", ["'time.alpha dt'", "letters, digits"]),
    ("dam_break", "solver.rtol=1e-30x", ["solver.rtol", "'1e-30x'", "number"]),
]


@pytest.mark.parametrize(("scene", "override", "parts"), [o for o in OVERRIDES if o[2]],
                         ids=[o[1] for o in OVERRIDES if o[2]])
def test_bad_override_exits_2_naming_key_and_value(capsys, tmp_path, scene, override, parts):
    for command in ("run", "build"):
        line = _rejects(capsys, tmp_path, [command, str(scene_path(scene)), "--set", override])
        for part in parts:
            assert part in line, f"{part!r} not in {line!r}"


def _at(scene, path: list[str]):
    for part in path:
        scene = scene[int(part)] if isinstance(scene, list) else scene[part]
    return scene


def _contains(resolved, raw) -> bool:
    """Every key of ``raw`` is in ``resolved`` with the same value (resolving only adds defaults)."""
    if isinstance(raw, dict):
        return isinstance(resolved, dict) and all(k in resolved and _contains(resolved[k], v) for k, v in raw.items())
    if isinstance(raw, list):
        return (isinstance(resolved, list) and len(resolved) == len(raw)
                and all(_contains(a, b) for a, b in zip(resolved, raw, strict=True)))
    return resolved == raw and type(resolved) is type(raw)


@pytest.mark.parametrize(("scene", "overrides"), [
    ("dam_break", ["d0=0.0365"]),  # column 0.146 m = 4 d0
    ("hydrostatic", ["d0=0.05"]),  # depth 0.2 m = 4 d0
    ("landslide", ["gauges.origin=toe", "gauges.x_m=[-2.6, 4.9]"]),  # inside (x_land, x_far) from the toe
    ("landslide", ["fluid.0.above_bed.x_m=[-1.5,-1.3]"]),  # against the landward wall, not in it
    ("dam_break", ["fluid.0.rectangle.x_m=[0.438, 0.584]"]),  # against the far wall
    ("dam_break", ["t_end=0.25", "output.snapshot_times_s=[0.0, 0.25]"]),
    ("dam_break", ["free_surface.beta=0.999"]),
    ("dam_break", ["solver.rtol=1e-6"]),  # a YAML 1.2 float without a dot
], ids=lambda v: v if isinstance(v, str) else " ".join(v))
def test_valid_neighbours_of_the_bad_values_are_accepted(scene, overrides):
    """The bounds are where the messages say: values just inside them load, as given."""
    resolved = load_scene(scene_path(scene), overrides)
    for item in overrides:
        path, value = parse_override(item)
        assert _at(resolved, path) == value, item
    if overrides == ["solver.rtol=1e-6"]:
        assert resolved["solver"]["rtol"] == 1e-6 and isinstance(resolved["solver"]["rtol"], float)


def test_every_real_scene_and_the_pipeline_column_are_valid():
    """Each shipped scene loads to a resolved scene that keeps every value of its file and is a
    fixed point of validation; the pipeline's single-phase column (at the shoreline, its corner on
    the slope) is a valid scene, and the same column moved 0.1 m landward, into the slope, is not."""
    from mps.variants import single_phase_scene

    for path in REAL_SCENES:
        resolved = load_scene(path)
        assert _contains(resolved, RAW[path.stem]), path.name
        assert validate_scene(resolved) == resolved, path.name
        assert resolved["kernel"]["re_pnd"] > 0 and "snapshot_times_s" in resolved["output"]  # defaults filled
    landslide = load_scene(scene_path("landslide"), ["d0=0.025"])
    single = single_phase_scene(landslide, 0.29, 0.24, "bed")
    assert single["fluid"][-1] == {"phase": "liquid", "rectangle": {"x_m": [0.0, 0.29], "z_m": [0.0, 0.24]}}
    assert [r["phase"] for r in single["fluid"]] == ["liquid", "liquid"]  # the sediment block is gone
    with pytest.raises(SceneError, match=r"fluid\.1\.rectangle.*\(-0\.1, 0\.0\) lies inside a wall"):
        single_phase_scene(landslide, 0.29, 0.24, "bed", x0_m=-0.1)


def test_unwritable_out_exits_2_before_compute(capsys, tmp_path):
    blocker = tmp_path / "file.zarr"
    blocker.write_text("not a store")
    capsys.readouterr()
    rc = main(["build", str(scene_path("dam_break")), "--out", str(blocker)])
    err = capsys.readouterr().err
    assert rc == 2 and "--out" in err and "not a directory" in err and len(err.strip().splitlines()) == 1
    rc = main(["build", str(scene_path("dam_break")), "--out", str(tmp_path / "store.nc")])
    err = capsys.readouterr().err
    assert rc == 2 and "ending in .zarr" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.zarr"]


# --------------------------------------------------------------------------------------------- (b) hypothesis

RAW = {p.stem: yaml.safe_load(p.read_text()) for p in REAL_SCENES}
TEXT = st.text(st.characters(blacklist_categories=("Cs",)), max_size=12)
LEAF = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6), TEXT,
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 0.0, -1.0, 1.0, 1e-9, 1e9, 0.5, 2.0, 100.0, 0.97, "paper", "box", "solid"]),
)
VALUE = st.one_of(LEAF, st.lists(LEAF, max_size=3), st.dictionaries(TEXT, LEAF, max_size=2))


def _paths(node, prefix=()):
    """Every key path of a nested scene (dict keys and list indices)."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else []
    for key, value in items:
        yield (*prefix, key)
        yield from _paths(value, (*prefix, key))


@st.composite
def mutated_scenes(draw):
    name = draw(st.sampled_from(sorted(RAW)))
    scene = copy.deepcopy(RAW[name])
    for _ in range(draw(st.integers(1, 2))):
        paths = list(_paths(scene))
        path = draw(st.sampled_from(paths))
        parent = scene
        for key in path[:-1]:
            parent = parent[key]
        action = draw(st.sampled_from(["replace", "replace", "delete", "unknown_key", "scale"]))
        if action == "replace":
            parent[path[-1]] = draw(VALUE)
        elif action == "delete":
            del parent[path[-1]]
        elif action == "unknown_key":
            target = parent[path[-1]] if isinstance(parent[path[-1]], dict) else parent
            if isinstance(target, dict):
                target[draw(TEXT.filter(lambda k, t=target: k not in t))] = draw(LEAF)
        elif isinstance(parent[path[-1]], int | float) and not isinstance(parent[path[-1]], bool):
            parent[path[-1]] = parent[path[-1]] * draw(st.sampled_from([-1, 0, 0.01, 3, 10, 100]))
    return name, scene


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mutated_scenes())
def test_mutated_scenes_are_rejected_cleanly_or_valid(capsys, tmp_path_factory, case):
    name, scene = case
    work = tmp_path_factory.mktemp("hyp")
    path = work / f"{name}.yaml"
    path.write_text(yaml.safe_dump(scene, allow_unicode=True))
    try:
        resolved = load_scene(path)  # only SceneError may come out of the loader
    except SceneError as err:
        message = str(err)
        assert len(message.splitlines()) == 1, message
        out_dir = work / "out"
        out_dir.mkdir()
        line = _rejects(capsys, out_dir, ["build", str(path)])
        assert line == f"mps: error: {message}"
    else:  # a valid mutation (say, a gauge moved inside the tank): resolved once and for all
        assert validate_scene(resolved) == resolved


@settings(max_examples=80, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from(sorted(RAW)),
       st.lists(st.sampled_from(["d0", "t_end", "scheme", "layout", "fluid", "physics", "kernel", "time",
                                 "free_surface", "solver", "gauges", "output", "checks", "x_m", "0", "1",
                                 "beta", "method", "type", "liquid", "density_kg_m3", "snapshot_times_s"])
                | TEXT.filter(lambda s: s and "." not in s), min_size=1, max_size=4),
       st.one_of(st.sampled_from(["0", "-1", ".nan", ".inf", "[", "{a: 1}", "null", "[0.1, 99]", "abc", "1e-7",
                                  "2001-01-01", "!!binary aGk=", "true", "0.05"]), TEXT))
def test_random_set_overrides_are_rejected_cleanly_or_valid(capsys, tmp_path_factory, name, keys, raw):
    item = f"{'.'.join(keys)}={raw}"
    try:
        resolved = load_scene(scene_path(name), [item])
    except SceneError as err:
        work = tmp_path_factory.mktemp("hyp_set")
        line = _rejects(capsys, work, ["build", str(scene_path(name)), f"--set={item}"])  # a value may start with "-"
        assert line == "mps: error: " + " ".join(str(err).splitlines())
    else:
        assert validate_scene(resolved) == resolved
