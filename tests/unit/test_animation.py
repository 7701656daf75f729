"""mps.animation: playback timing, format choice and the written videos (frame counts read back)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from PIL import Image

from mps import KIND_DUMMY, KIND_LIQUID, KIND_SOLID, KIND_WALL
from mps.animation import animate, ffmpeg_exe, frame_repeats, resolve_format


def test_frame_repeats_follow_simulated_time():
    # uneven snapshots 0, 0.1, 0.3, 0.8 s at 0.5 simulated s per video s and 10 fps:
    # held 0.2, 0.4, 1.0 s of video, the last one 1.5 s
    reps = frame_repeats(np.array([0.0, 0.1, 0.3, 0.8]), fps=10, speed=0.5, hold_last_s=1.5)
    assert reps.tolist() == [2, 4, 10, 15]
    # a snapshot shorter than one video frame is still shown once
    assert frame_repeats(np.array([0.0, 0.001]), fps=10, speed=1.0, hold_last_s=0.0).tolist() == [1, 1]


def test_resolve_format_names_the_key_and_allowed_values():
    with pytest.raises(ValueError, match=r"animations.format 'avi'.*auto, mp4, gif"):
        resolve_format("avi")
    assert resolve_format("gif") == "gif"
    assert resolve_format("auto") == ("mp4" if ffmpeg_exe() else "gif")


def _snapshots(times):
    """A small fake snapshots group: a liquid and a solid block moving right over walls."""
    kind = np.array([KIND_LIQUID] * 20 + [KIND_SOLID] * 10 + [KIND_WALL] * 8 + [KIND_DUMMY] * 8, np.int8)
    rng = np.random.default_rng(0)
    x0, z0 = rng.uniform(0.0, 1.0, len(kind)), rng.uniform(-0.2, 0.2, len(kind))
    moving = kind <= KIND_SOLID
    x = np.array([x0 + 0.1 * t * moving for t in times], np.float32).reshape(len(times), len(kind))
    z = np.array([z0 for _ in times], np.float32).reshape(len(times), len(kind))
    return xr.Dataset({"x": (("time", "particle"), x), "z": (("time", "particle"), z),
                       "kind": ("particle", kind)}, coords={"time": np.asarray(times, float)})


def test_gif_has_one_frame_per_repeat(tmp_path):
    times = [0.0, 0.2, 0.4, 1.0]
    out = tmp_path / "run.gif"
    n = animate(_snapshots(times), np.array([0.5]), ["gauge 0.5 m"], str(out), fmt="gif", title="test",
                x_range=(0.0, 1.2), z_range=(-0.3, 0.3), fps=5, speed=1.0, hold_last_s=0.4, width_px=400, dpi=80)
    assert n == int(frame_repeats(np.array(times), 5, 1.0, 0.4).sum()) == 1 + 1 + 3 + 2
    with Image.open(out) as im:
        assert im.size[0] == 400 and im.size[1] % 2 == 0
        # one GIF image per snapshot, shown for its repeats / fps
        assert im.n_frames == len(times)
        durations = []
        for k in range(im.n_frames):
            im.seek(k)
            durations.append(im.info["duration"])
    assert durations == [1000 * r / 5 for r in frame_repeats(np.array(times), 5, 1.0, 0.4)]


@pytest.mark.skipif(ffmpeg_exe() is None, reason="no ffmpeg (imageio-ffmpeg) installed")
def test_mp4_frame_count_and_even_size(tmp_path):
    import imageio_ffmpeg

    times = [0.0, 0.1, 0.2]
    out = tmp_path / "run.mp4"
    n = animate(_snapshots(times), np.array([0.5]), ["gauge 0.5 m"], str(out), fmt="mp4", title="test",
                x_range=(0.0, 1.2), z_range=(-0.3, 0.3), fps=10, speed=0.5, hold_last_s=0.5, width_px=320, dpi=80)
    assert n == 2 + 2 + 5
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == n
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert meta["size"][0] == 320 and meta["size"][1] % 2 == 0
    reader.close()


def test_empty_run_is_refused(tmp_path):
    with pytest.raises(ValueError, match="no snapshots"):
        animate(_snapshots([]), np.array([]), [], str(tmp_path / "x.gif"), fmt="gif", title="",
                x_range=(0, 1), z_range=(0, 1))
