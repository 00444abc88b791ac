"""Pictures of a run: the track over the map or obstacles, errors and actuator use over time.

* ``plot_track``: the obstacles (land of a map in grey, circles and
  polygons filled, the ``D_safe`` clearance zone dashed around them), the
  planned path (the route's global path thin and grey where the avoidance
  left it, the followed path green), the waypoints, the ship's track, its
  hull outline at regular intervals (to scale) and, with obstacles, the
  closest approach: the ship there and the circle of that least clearance.
* ``plot_time_series``: cross-track and along-track errors, heading
  error, surge force and yaw moment against their limits (dashed).
* ``hull_polygon``: the outline of the hull, ``length`` by ``beam``,
  at a pose (bow pointed), used by both and by ``amsv_blocks.app.animation``.

The supply vessel of the model is 76.2 m long (MSS ``supply.m``); the model
gives no beam, so the outline uses 18.8 m (a length-beam ratio of about 4,
usual for offshore supply vessels): only the picture depends on it.

The functions draw on a figure they return and do no file I/O; save with
``fig.savefig(...)``.
"""

from __future__ import annotations

import math

import numpy as np

from amsv_blocks.utils import wrap_angle

__all__ = [
    "SHIP_LENGTH_M",
    "SHIP_BEAM_M",
    "hull_polygon",
    "plot_obstacles",
    "plot_track",
    "plot_time_series",
    "fixed_margins",
]

SHIP_LENGTH_M = 76.2  # supply vessel length (m), MSS supply.m
SHIP_BEAM_M = 18.8  # outline beam (m), length-beam ratio ~4 (pictures only)

#: Hull outline in body axes, fractions of (length, beam): x forward, y to port.
_HULL = np.array([
    [0.5, 0.0], [0.32, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.32, -0.5],
])  # fmt: skip


def fixed_margins(fig, *, left: float = 0.85, right: float = 0.2, bottom: float = 0.6, top: float = 0.45,
                  hspace: float | None = None):
    """Place a figure's axes with margins fixed in inches (instead of a layout engine).

    matplotlib's constrained layout measures every tick label and legend
    before each draw: it was about a third of the CPU time of saving the
    run's figures (0.66 against 0.43 s for the time series of an 80,307-sample
    run, ``benchmarks/bench_run.py``). Margins fixed in inches keep the labels
    inside at every figure height these plots use.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (its layout engine is switched off).
    left, right, bottom, top : float
        Margins (inches).
    hspace : float, optional
        Vertical space between stacked axes (fraction of an axes' height).

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``.
    """
    w, h = fig.get_size_inches()
    fig.set_layout_engine("none")
    fig.subplots_adjust(left=left / w, right=1.0 - right / w, bottom=bottom / h, top=1.0 - top / h, hspace=hspace)
    return fig


def hull_polygon(x: float, y: float, psi: float, length: float = SHIP_LENGTH_M,
                 beam: float = SHIP_BEAM_M) -> np.ndarray:
    """The hull outline at a pose, as polygon vertices.

    Parameters
    ----------
    x, y : float
        Position of the hull centre (m, east and north).
    psi : float
        Heading (rad, from the x axis, counter-clockwise).
    length, beam : float
        Hull size (m).

    Returns
    -------
    ndarray, shape (5, 2)
        Vertices, bow first; the bow is ``length / 2`` ahead of ``(x, y)``.
    """
    body = _HULL * np.array([length, beam])
    c, s = math.cos(psi), math.sin(psi)
    return np.column_stack([x + c * body[:, 0] - s * body[:, 1], y + s * body[:, 0] + c * body[:, 1]])


def plot_obstacles(ax, field, d_safe: float | None = None):
    """Draw an obstacle field: a map's land, or circles and polygons, and the clearance zone.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    field : ObstacleSet or OccupancyMap or None
        The obstacles (``None``: nothing drawn).
    d_safe : float, optional
        Safe distance (m): drawn dashed around each circle and polygon, and as
        a contour of the map's clearance.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    import matplotlib.patches as mpatches

    if field is None:
        return ax
    if hasattr(field, "image"):  # an OccupancyMap: land dark, water white
        x0, x1, y0, y1 = field.extent
        land = ~np.asarray(field.free, dtype=bool)
        ax.imshow(np.where(land, 0.55, 1.0), cmap="gray", vmin=0, vmax=1, origin="lower",
                  extent=(x0, x1, y0, y1), interpolation="nearest", zorder=0)
        if d_safe:
            xs = np.linspace(x0, x1, 300)
            ys = np.linspace(y0, y1, 180)
            X, Y = np.meshgrid(xs, ys)
            C = np.asarray(field.clearance(X.ravel(), Y.ravel())).reshape(X.shape)
            ax.contour(X, Y, C, levels=[d_safe], colors="0.35", linestyles="--", linewidths=0.8, zorder=1)
        ax.plot([], [], color="0.55", lw=6, label="land")
        return ax
    labelled = False
    for ob in field:
        label = None if labelled else "obstacle"
        if hasattr(ob, "radius"):
            ax.add_patch(mpatches.Circle((ob.x, ob.y), ob.radius, fc="0.6", ec="0.25", zorder=2, label=label))
            if d_safe:
                ax.add_patch(mpatches.Circle((ob.x, ob.y), ob.radius + d_safe, fill=False, ec="0.35", ls="--",
                                             lw=0.8, zorder=2))
        else:
            geom = ob.geometry
            ax.add_patch(mpatches.Polygon(np.asarray(geom.exterior.coords), fc="0.6", ec="0.25", zorder=2,
                                          label=label))
            if d_safe:
                zone = geom.buffer(d_safe)
                ax.plot(*np.asarray(zone.exterior.coords).T, color="0.35", ls="--", lw=0.8, zorder=2)
        labelled = True
    if d_safe and labelled:
        ax.plot([], [], color="0.35", ls="--", lw=0.8, label=f"D_safe = {d_safe:g} m")
    return ax


def plot_track(result, path=None, field=None, *, global_path=None, d_safe: float | None = None,
               ship_every_s: float | None = None, waypoints=None, title: str | None = None, ax=None):
    """The track of a run over its obstacles, with the planned path and the ship's outline.

    Parameters
    ----------
    result : RunResult or RunData
        The run (signals ``x``, ``y``, ``psi``).
    path : ReferencePath, optional
        The path the ship followed.
    field : ObstacleSet or OccupancyMap, optional
        The obstacles.
    global_path : ReferencePath, optional
        The route's path before avoidance (drawn thin and grey).
    d_safe : float, optional
        Safe distance of the avoidance (m).
    ship_every_s : float, optional
        Interval between hull outlines (s); default about twelve outlines.
    waypoints : array_like, optional
        ``(n, >= 2)`` route points to mark.
    title : str, optional
        Axes title.
    ax : matplotlib.axes.Axes, optional
        Draw there (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import matplotlib.patches as mpatches
    import matplotlib.pyplot as plt

    t = np.asarray(result.t)
    x, y, psi = (np.asarray(result[k]) for k in ("x", "y", "psi"))
    if ax is None:
        # the figure's shape follows the track's (a long straight run is not drawn in a square)
        xs, ys = [x], [y]
        if path is not None:
            _, px, py, _, _ = path.sample(10.0)
            xs.append(px)
            ys.append(py)
        if hasattr(field, "extent"):
            xs.append(np.array(field.extent[:2]))
            ys.append(np.array(field.extent[2:]))
        span_x = np.ptp(np.concatenate(xs)) + 300.0
        span_y = np.ptp(np.concatenate(ys)) + 300.0
        height = float(np.clip(10.0 * span_y / span_x + 1.2, 4.0, 9.0))
        fig, ax = plt.subplots(figsize=(10, height))
        fixed_margins(fig, top=0.45 if title else 0.2)
    else:
        fig = ax.figure
    plot_obstacles(ax, field, d_safe)
    if global_path is not None and path is not None and abs(global_path.length - path.length) > 1e-6:
        _, gx, gy, _, _ = global_path.sample(2.0)
        ax.plot(gx, gy, color="0.5", lw=0.9, ls=":", label="route before avoidance", zorder=3)
    if path is not None:
        _, px, py, _, _ = path.sample(2.0)
        ax.plot(px, py, color="tab:green", lw=1.4, label="planned path", zorder=3)
    if waypoints is not None:
        W = np.asarray(waypoints, dtype=float)
        ax.plot(W[:, 0], W[:, 1], "o", mfc="white", mec="tab:blue", ms=7, mew=1.5, label="waypoints", zorder=5)
    ax.plot(x, y, color="tab:red", lw=1.1, label="track", zorder=4)
    _mark_faults(ax, result, t, x, y)
    n_out = 12
    every = ship_every_s if ship_every_s else max((t[-1] - t[0]) / n_out, 1e-9)
    dt = t[1] - t[0] if len(t) > 1 else 1.0
    step = max(1, int(round(every / dt)))
    for i, k in enumerate(range(0, len(t), step)):
        ax.add_patch(mpatches.Polygon(hull_polygon(x[k], y[k], psi[k]), fc="tab:blue", ec="navy", alpha=0.55,
                                      lw=0.6, zorder=6, label="ship (to scale)" if i == 0 else None))
    if field is not None:
        c = np.asarray(field.clearance(x, y), dtype=float)
        k = int(np.argmin(c))
        ax.add_patch(mpatches.Circle((x[k], y[k]), max(c[k], 0.0), fill=False, ec="tab:orange", lw=1.3, zorder=7,
                                     label=f"least clearance {c[k]:.0f} m (t = {t[k]:.0f} s)"))
        ax.add_patch(mpatches.Polygon(hull_polygon(x[k], y[k], psi[k]), fc="tab:orange", ec="k", lw=0.6, zorder=7))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.legend(loc="best", fontsize=8, framealpha=0.9)
    if title:
        ax.set_title(title)
    return fig


def _mark_faults(ax, result, t, x, y) -> None:
    """Draw the track over each fault's window thick, labelled with the fault and its times."""
    scenario = getattr(result, "scenario", None)
    faults = getattr(scenario, "faults", ()) or ()
    colours = ("tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "black", "tab:gray")
    for i, f in enumerate(faults):
        w = (t >= f.start) & (t < f.end)
        if w.any():
            ax.plot(x[w], y[w], color=colours[i % len(colours)], lw=4.0, alpha=0.8, zorder=4.5,
                    label=f"{f.kind} {f.start:.0f}-{f.end:.0f} s")


def plot_time_series(result, *, tau_u_max: float = math.inf, tau_r_max: float = math.inf,
                     title: str | None = None):
    """Errors and actuator use of a run over time, against the actuator limits.

    Parameters
    ----------
    result : RunResult or RunData
        The run (signals ``y_e``, ``x_e``, ``psi``, ``psi_d``, ``tau_u``, ``tau_r``).
    tau_u_max, tau_r_max : float
        Surge-force and yaw-moment limits (N, N m), drawn dashed when finite.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Four panels sharing the time axis.
    """
    import matplotlib.pyplot as plt

    t = np.asarray(result.t)
    fig, axs = plt.subplots(4, 1, figsize=(10, 8.5), sharex=True)
    fixed_margins(fig, top=0.5 if title else 0.2, hspace=0.12)
    axs[0].plot(t, result["y_e"], color="tab:red", lw=1, label="cross-track y_e")
    axs[0].plot(t, result["x_e"], color="tab:blue", lw=1, label="along-track x_e")
    axs[0].set_ylabel("error (m)")
    head = np.degrees(wrap_angle(np.asarray(result["psi"]) - np.asarray(result["psi_d"])))
    axs[1].plot(t, head, color="tab:purple", lw=1, label="psi - psi_d")
    if "beta" in result.signals:
        axs[1].plot(t, np.degrees(result["beta"]), color="0.4", lw=0.8, label="sideslip beta")
    if "beta_hat" in result.signals:
        axs[1].plot(t, np.degrees(result["beta_hat"]), color="tab:green", lw=0.8, ls="--", label="estimate beta_hat")
    axs[1].set_ylabel("angle (deg)")
    for ax, sig, limit, scale, unit in ((axs[2], "tau_u", tau_u_max, 1e3, "kN"),
                                        (axs[3], "tau_r", tau_r_max, 1e6, "MN m")):
        val = np.asarray(result[sig]) / scale
        ax.plot(t, val, color="tab:brown", lw=0.8, label=sig)
        if math.isfinite(limit):
            for sgn in (1, -1):
                ax.axhline(sgn * limit / scale, color="k", ls="--", lw=0.9,
                           label=f"limit {limit / scale:.3g} {unit}" if sgn > 0 else None)
        # a short start-up peak would flatten the rest: scale to the bulk, name the peak
        bulk = float(np.percentile(np.abs(val), 99.0)) if val.size else 0.0
        top = 1.25 * max(bulk, limit / scale if math.isfinite(limit) else 0.0, 1e-12)
        k = int(np.argmax(np.abs(val))) if val.size else 0
        if val.size and abs(val[k]) > top:
            ax.set_ylim(-top, top)
            ax.annotate(f"peak {val[k]:.3g} {unit} at t = {t[k]:.1f} s (off scale)", xy=(0.01, 0.96),
                        xycoords="axes fraction", va="top", fontsize=8, color="tab:brown",
                        bbox={"fc": "white", "ec": "none", "alpha": 0.8})
        ax.set_ylabel(f"{sig} ({unit})")
    axs[-1].set_xlabel("t (s)")
    for ax in axs:
        ax.grid(True, lw=0.3, alpha=0.6)
        ax.legend(loc="upper right", fontsize=8, ncol=3)
    if title:
        fig.suptitle(title)
    return fig
