"""Animations of a run: one frame per stored snapshot, encoded as MP4 (or GIF without an encoder).

Each snapshot is drawn once with matplotlib; the frames are encoded by ``imageio-ffmpeg``
(MP4, H.264, through the ffmpeg binary its wheel ships) or, where that package or its binary
is missing, by Pillow (GIF, one image per snapshot with its display duration). Liquid, solid,
pressure walls, dummy walls (and, for the bed variant, the frozen bed) are coloured apart;
gauge positions are dashed vertical lines; every frame carries its simulated time.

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
    if fmt not in ("mp4", "gif"):
        raise ValueError(f"animation format {fmt!r}: must be 'mp4' or 'gif' (resolve_format)")
    sink = _Mp4(out, fig, fps) if fmt == "mp4" else _Gif(out, fps)
    try:
        for k, t in enumerate(times):
            for name, sel in groups:
                scatters[name].set_offsets(np.column_stack([x[k, sel], z[k, sel]]))
            stamp.set_text(f"t = {t:.2f} s")
            fig.canvas.draw()  # each snapshot is drawn once, however long it is shown
            sink.add(np.asarray(fig.canvas.buffer_rgba())[..., :3], int(repeats[k]))
    finally:
        plt.close(fig)
        sink.close()
    return int(repeats.sum())


class _Mp4:
    """H.264 through imageio-ffmpeg's ffmpeg; a snapshot shown for n frames is sent n times."""

    def __init__(self, out: str, fig, fps: float):
        import imageio_ffmpeg

        width, height = fig.canvas.get_width_height()
        self.writer = imageio_ffmpeg.write_frames(out, (width, height), fps=fps, codec="libx264", pix_fmt_in="rgb24",
                                                  pix_fmt_out="yuv420p", macro_block_size=2,
                                                  ffmpeg_log_level="error")
        self.writer.send(None)  # starts ffmpeg

    def add(self, rgb: np.ndarray, n: int) -> None:
        data = np.ascontiguousarray(rgb).tobytes()
        for _ in range(n):
            self.writer.send(data)

    def close(self) -> None:
        self.writer.close()


class _Gif:
    """One palette image per snapshot with its display duration (Pillow), written on close."""

    def __init__(self, out: str, fps: float):
        self.out, self.fps = out, fps
        self.images, self.durations = [], []

    def add(self, rgb: np.ndarray, n: int) -> None:
        from PIL import Image

        self.images.append(Image.fromarray(np.ascontiguousarray(rgb)).convert("P", palette=Image.Palette.ADAPTIVE))
        self.durations.append(int(round(1000.0 * n / self.fps)))  # ms

    def close(self) -> None:
        if self.images:
            self.images[0].save(self.out, save_all=True, append_images=self.images[1:], duration=self.durations,
                                loop=0)
