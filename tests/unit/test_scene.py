"""Scene loading: overrides, validation messages, defaults."""

import pytest

from mps.scene import SceneError, load_scene


def test_dam_break_scene_resolves_defaults():
    scene = load_scene("config/scenes/dam_break.yaml")
    assert scene["kernel"]["re_pnd"] == 2.1
    assert scene["kernel"]["re_lap"] == 3.1
    assert scene["free_surface"]["beta"] == 0.97
    assert scene["time"]["alpha_dt"] == 0.1


def test_override_dotted_key():
    scene = load_scene("config/scenes/dam_break.yaml", ["d0=0.01", "time.alpha_dt=0.2"])
    assert scene["d0"] == 0.01
    assert scene["time"]["alpha_dt"] == 0.2


def test_out_of_range_value_names_key_value_and_bound():
    with pytest.raises(SceneError, match=r"time\.alpha_dt = 5.*<= 2"):
        load_scene("config/scenes/dam_break.yaml", ["time.alpha_dt=5"])


def test_unknown_key_rejected():
    with pytest.raises(SceneError, match="unknown key"):
        load_scene("config/scenes/dam_break.yaml", ["physics.colour=blue"])


def test_unknown_scheme_rejected():
    with pytest.raises(SceneError, match="scheme"):
        load_scene("config/scenes/dam_break.yaml", ["scheme=nope"])
