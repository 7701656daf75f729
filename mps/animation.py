"""Animations of a run: one frame per stored snapshot, encoded as MP4 (or GIF without an encoder).

Frames are drawn with matplotlib and written by its animation writers: ``FFMpegWriter`` with
the ffmpeg binary that the ``imageio-ffmpeg`` wheel ships (MP4, H.264), or ``PillowWriter``
(GIF) where that package or its binary is missing. Liquid, solid, pressure walls, dummy walls
(and, for the bed variant, the frozen bed) are coloured apart; gauge positions are dashed
vertical lines; every frame carries its simulated time.

Playback follows simulated time: a snapshot is held until the next one is due at ``speed``
simulated seconds per second of video (snapshot intervals may be uneven), the last one for
``hold_last_s``.
"""

from __future__ import annotations

import numpy as np

from mps import KIND_DUMMY, KIND_LIQUID, KIND_SOLID, KIND_WALL

FORMATS = ("auto", "mp4", "gif")
COLOURS = {"liquid": "#3b7dd8", "solid": "#b5651d", "wall": "0.35", "dummy": "0.72", "frozen": "#5c3317"}
LABELS = {"liquid": "water", "solid": "sediment", "wall": "wall", "dummy": "wall (dummy)", "frozen": "frozen bed"}


def ffmpeg_exe() -> str | None:
    """The ffmpeg binary of imageio-ffmpeg, or None if the package or its binary is missing."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError, OSError):
        return None


def resolve_format(fmt: str) -> str:
    """``mp4`` or ``gif`` for ``fmt`` in FORMATS (``auto``: MP4 when an encoder is there)."""
    if fmt not in FORMATS:
        raise ValueError(f"animations.format {fmt!r}: must be one of {', '.join(FORMATS)}")
    if fmt == "auto":
        return "mp4" if ffmpeg_exe() else "gif"
    if fmt == "mp4" and not ffmpeg_exe():
        raise ValueError("animations.format 'mp4': no encoder (pip install imageio-ffmpeg), or use 'gif' / 'auto'")
    return fmt


def frame_repeats(times: np.ndarray, fps: float, speed: float, hold_last_s: float) -> np.ndarray:
    """Video frames per snapshot: each held for (t_next - t) / speed seconds of video (at least one)."""
    times = np.asarray(times, dtype=float)
    if len(times) == 0:
        return np.zeros(0, dtype=int)
    shown = np.append(np.diff(times) / speed, hold_last_s)
    return np.maximum(1, np.rint(shown * fps)).astype(int)


def _groups(kind: np.ndarray, frozen: np.ndarray | None) -> list[tuple[str, np.ndarray]]:
    frozen = np.zeros(len(kind), bool) if frozen is None else np.asarray(frozen, bool)
    groups = [("dummy", (kind == KIND_DUMMY) & ~frozen), ("wall", (kind == KIND_WALL) & ~frozen),
              ("frozen", frozen), ("solid", kind == KIND_SOLID), ("liquid", kind == KIND_LIQUID)]
    return [(name, sel) for name, sel in groups if np.any(sel)]


def animate(snapshots, gauge_x: np.ndarray, gauge_labels: list[str], out: str, *, fmt: str, title: str,
            x_range, z_range, fps: float = 10.0, speed: float = 0.5, hold_last_s: float = 1.0,
            width_px: int = 1280, dpi: int = 100, marker_size: float = 1.0,
            frozen: np.ndarray | None = None) -> int:
    """Write the animation of a ``snapshots`` group to ``out``; returns the number of video frames.

    ``gauge_x`` are scene x positions (the ``gauge_x_abs`` of a run store) and ``gauge_labels``
    their names; ``fmt`` is ``mp4`` or ``gif`` (see :func:`resolve_format`).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation

    times = np.asarray(snapshots.time.values, dtype=float)
    if len(times) == 0:
        raise ValueError("the run holds no snapshots (output.snapshot_times_s)")
    repeats = frame_repeats(times, fps, speed, hold_last_s)
    kind = np.asarray(snapshots.kind.values)
    (x0, x1), (z0, z1) = x_range, z_range
    width_in = width_px / dpi
    # equal aspect plus room for the title, axis labels and the legend; even, as H.264 needs
    height_px = 2 * round((width_px * (z1 - z0) / (x1 - x0) + 150) / 2)
    fig, ax = plt.subplots(figsize=(width_in, height_px / dpi), dpi=dpi, layout="constrained")
    ax.set_xlim(x0, x1)
    ax.set_ylim(z0, z1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(title, fontsize=10)
    groups = _groups(kind, frozen)
    x, z = snapshots.x.values, snapshots.z.values
    scatters = {name: ax.scatter(x[0, sel], z[0, sel], s=marker_size, c=COLOURS[name], lw=0, label=LABELS[name])
                for name, sel in groups}
    for gx, label in zip(gauge_x, gauge_labels, strict=True):
        ax.axvline(gx, color="crimson", lw=0.8, ls="--")
        ax.text(gx, z1, f" {label}", color="crimson", fontsize=8, va="top", ha="left")
    stamp = ax.text(0.01, 0.97, "", transform=ax.transAxes, fontsize=11, va="top", ha="left",
                    bbox=dict(fc="white", ec="0.7", alpha=0.85))
    fig.legend(loc="outside lower center", ncols=len(groups), fontsize=8, frameon=False,
               markerscale=max(1.0, 3.0 / np.sqrt(marker_size)))
    if fmt == "mp4":
        matplotlib.rcParams["animation.ffmpeg_path"] = ffmpeg_exe()
        writer = animation.FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    elif fmt == "gif":
        writer = animation.PillowWriter(fps=fps)
    else:
        raise ValueError(f"animation format {fmt!r}: must be 'mp4' or 'gif' (resolve_format)")
    n_frames = 0
    with writer.saving(fig, out, dpi=dpi):
        for k, t in enumerate(times):
            for name, sel in groups:
                scatters[name].set_offsets(np.column_stack([x[k, sel], z[k, sel]]))
            stamp.set_text(f"t = {t:.2f} s")
            for _ in range(repeats[k]):
                writer.grab_frame()
                n_frames += 1
    plt.close(fig)
    return n_frames
