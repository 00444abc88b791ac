"""Play a run back: the ship moving along its track over the map or obstacles.

``animate_run`` builds a ``matplotlib.animation.FuncAnimation``: the
static picture of ``plot_track`` without the hull
outlines (obstacles, clearance zone, planned path), then per frame the
track so far, the hull at its pose (to scale), a short heading-command
arrow, and the time, cross-track error and speed in a corner; a small
panel beside it follows the cross-track error. ``save_animation``
writes it as GIF through Pillow, or as MP4 when ffmpeg is present (asked for
with an ``.mp4`` name; without ffmpeg the GIF is written instead and its
name returned).

Frames: the samples shown are ``frame_indices`` of the run, either
``frames`` of them spread evenly over the run (first and last included) or
every ``stride``-th sample; the animation has exactly that many frames.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from amsv_blocks.app.plotting import hull_polygon, plot_obstacles

__all__ = ["frame_indices", "animate_run", "save_animation"]


def frame_indices(n_samples: int, frames: int | None = None, stride: int | None = None) -> np.ndarray:
    """The sample indices an animation shows.

    Parameters
    ----------
    n_samples : int
        Samples in the run (>= 1).
    frames : int, optional
        Number of frames, spread evenly over the run, first and last sample
        included (capped at ``n_samples``). Default 200 unless ``stride`` is given.
    stride : int, optional
        Show every ``stride``-th sample instead (the last one too).

    Returns
    -------
    ndarray of int
        Increasing sample indices, no repeats.

    Raises
    ------
    ValueError
        Both or a non-positive ``frames`` / ``stride``, or no samples.
    """
    if n_samples < 1:
        raise ValueError(f"n_samples must be >= 1, got {n_samples!r}")
    if frames is not None and stride is not None:
        raise ValueError("give frames or stride, not both")
    if stride is not None:
        if int(stride) != stride or stride < 1:
            raise ValueError(f"stride must be a positive integer, got {stride!r}")
        idx = np.arange(0, n_samples, int(stride))
        return idx if idx[-1] == n_samples - 1 else np.append(idx, n_samples - 1)
    frames = 200 if frames is None else frames
    if int(frames) != frames or frames < 1:
        raise ValueError(f"frames must be a positive integer, got {frames!r}")
    frames = min(int(frames), n_samples)
    if frames == 1:
        return np.array([n_samples - 1])
    return np.unique(np.round(np.linspace(0, n_samples - 1, frames)).astype(int))


def _fit_box(x0: float, x1: float, y0: float, y1: float, aspect: float):
    """Widen the shorter side of a box about its centre to width / height = ``aspect``."""
    w, h = x1 - x0, y1 - y0
    if w < aspect * h:
        c, w = 0.5 * (x0 + x1), aspect * h
        x0, x1 = c - 0.5 * w, c + 0.5 * w
    else:
        c, h = 0.5 * (y0 + y1), w / aspect
        y0, y1 = c - 0.5 * h, c + 0.5 * h
    return (x0, x1), (y0, y1)


def animate_run(result, path=None, field=None, *, d_safe: float | None = None, frames: int | None = None,
                stride: int | None = None, fps: int = 20, title: str | None = None):
    """An animation of a run.

    Parameters
    ----------
    result : RunResult or RunData
        The run (signals ``x``, ``y``, ``psi``, ``y_e``, ``U``; ``psi_d`` if present).
    path : ReferencePath, optional
        The path followed.
    field : ObstacleSet or OccupancyMap, optional
        The obstacles.
    d_safe : float, optional
        Safe distance drawn around the obstacles (m).
    frames, stride : int, optional
        Which samples become frames (``frame_indices``).
    fps : int
        Frames per second of playback.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        With ``.indices`` (the samples shown) and ``.fps``; save with ``save_animation``.
    """
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.patches import Polygon

    t = np.asarray(result.t)
    x, y, psi = (np.asarray(result[k]) for k in ("x", "y", "psi"))
    ye = np.asarray(result["y_e"])
    speed = np.asarray(result["U"]) if "U" in result.signals else np.hypot(np.gradient(x, t), np.gradient(y, t))
    psi_d = np.asarray(result["psi_d"]) if "psi_d" in result.signals else None
    idx = frame_indices(len(t), frames, stride)

    fig, (ax, ax_e) = plt.subplots(1, 2, figsize=(10, 5.2), dpi=80, width_ratios=(3, 1), layout="constrained")
    plot_obstacles(ax, field, d_safe)
    if path is not None:
        _, px, py, _, _ = path.sample(2.0)
        ax.plot(px, py, color="tab:green", lw=1.2, label="planned path")
    ax.plot(x, y, color="tab:red", lw=0.6, alpha=0.25)
    # fixed limits: the whole track and path with a margin of about two ship lengths
    xs, ys = [x], [y]
    if path is not None:
        _, px, py, _, _ = path.sample(10.0)
        xs.append(px)
        ys.append(py)
    xs, ys = np.concatenate(xs), np.concatenate(ys)
    pad = 160.0
    (x0, x1), (y0, y1) = _fit_box(xs.min() - pad, xs.max() + pad, ys.min() - pad, ys.max() + pad, 1.25)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.grid(True, lw=0.3, alpha=0.6)
    (trail,) = ax.plot([], [], color="tab:red", lw=1.4, label="track")
    hull = Polygon(hull_polygon(x[0], y[0], psi[0]), fc="tab:blue", ec="navy", zorder=8, label="ship (to scale)")
    ax.add_patch(hull)
    (cmd,) = ax.plot([], [], color="tab:purple", lw=1.2, zorder=9, label="heading command")
    text = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", ha="left", fontsize=9, family="monospace",
                   bbox={"fc": "white", "ec": "0.7", "alpha": 0.85})
    ax.legend(loc="lower right", fontsize=8, framealpha=0.9)
    ax_e.plot(t, ye, color="0.75", lw=0.8)
    (ye_line,) = ax_e.plot([], [], color="tab:red", lw=1.2)
    (ye_dot,) = ax_e.plot([], [], "o", color="tab:red", ms=4)
    ax_e.set_xlabel("t (s)")
    ax_e.set_ylabel("cross-track y_e (m)")
    ax_e.grid(True, lw=0.3, alpha=0.6)
    if title:
        fig.suptitle(title)
    arrow = 3.0 * 76.2

    def draw(i):
        k = int(idx[i])
        trail.set_data(x[: k + 1], y[: k + 1])
        hull.set_xy(hull_polygon(x[k], y[k], psi[k]))
        if psi_d is not None:
            cmd.set_data([x[k], x[k] + arrow * math.cos(psi_d[k])], [y[k], y[k] + arrow * math.sin(psi_d[k])])
        text.set_text(f"t   = {t[k]:7.1f} s\ny_e = {ye[k]:7.2f} m\nU   = {speed[k]:7.2f} m/s")
        ye_line.set_data(t[: k + 1], ye[: k + 1])
        ye_dot.set_data([t[k]], [ye[k]])
        return trail, hull, cmd, text, ye_line, ye_dot

    # lay the figure out once: a layout engine re-run on every frame triples the writing time
    fig.canvas.draw()
    fig.set_layout_engine("none")
    anim = animation.FuncAnimation(fig, draw, frames=len(idx), interval=1000.0 / fps, blit=False, repeat=False)
    anim.indices = idx
    anim.fps = int(fps)
    anim.figure_ = fig
    return anim


def save_animation(anim, filename, *, progress: bool = False) -> pathlib.Path:
    """Write an animation: ``.gif`` through Pillow, ``.mp4`` through ffmpeg when it is present.

    Parameters
    ----------
    anim : matplotlib.animation.FuncAnimation
        From ``animate_run``.
    filename : str or os.PathLike
        Target; an ``.mp4`` name without ffmpeg on the machine writes the GIF
        beside it instead.
    progress : bool
        Show a progress bar over the frames.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ValueError
        A suffix other than ``.gif`` or ``.mp4``.
    """
    from matplotlib import animation

    p = pathlib.Path(filename)
    if p.suffix not in (".gif", ".mp4"):
        raise ValueError(f"animation file must end in .gif or .mp4, got {p.name!r}")
    fps = getattr(anim, "fps", 20)
    if p.suffix == ".mp4" and not animation.writers.is_available("ffmpeg"):
        p = p.with_suffix(".gif")
    writer = animation.FFMpegWriter(fps=fps) if p.suffix == ".mp4" else animation.PillowWriter(fps=fps)
    callback = None
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(getattr(anim, "indices", [])) or None, desc=f"animation {p.name}", unit="frame")
        callback = lambda i, n: bar.update(1)  # noqa: E731
    try:
        anim.save(p, writer=writer, progress_callback=callback)
    finally:
        if bar is not None:
            bar.close()
        import matplotlib.pyplot as plt

        if getattr(anim, "figure_", None) is not None:
            plt.close(anim.figure_)
    return p
