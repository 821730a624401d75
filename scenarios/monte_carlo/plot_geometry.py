"""Box-plot and histogram geometry for the Monte Carlo recording (numpy only, no Rerun).

Rerun has no box-plot archetype, and its bar chart draws index ticks without labels: both plots
are drawn here as line strips and labelled points in 2D drawing coordinates (x to the right,
y *down*, Rerun's 2D convention), with labelled value axes in the metric's unit, linear or
logarithmic. :mod:`scenarios.monte_carlo.recording` logs them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "BOX_HEIGHT",
    "BOX_PITCH",
    "SERIES_COLORS",
    "ValueAxis",
    "bin_edges",
    "bins_markdown",
    "box_plot_bounds",
    "box_plot_geometry",
    "histogram",
    "histogram_bounds",
    "histogram_geometry",
    "reference_geometry",
    "value_axis",
]

#: Colours cycled over the series of a panel.
SERIES_COLORS: tuple[tuple[int, int, int], ...] = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)

BOX_HEIGHT = 100.0  # drawing units spanned by the value axis
BOX_PITCH = 12.0  # drawing units between boxes
_BOX = 7.0  # box width


def histogram(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Counts of the finite ``values`` in the bins ``edges``."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    counts, _ = np.histogram(v, bins=edges)
    return counts


def _log_ticks(vmin: float, vmax: float) -> np.ndarray:
    """1, 2 and 5 times the powers of ten between ``vmin`` and ``vmax`` (both > 0)."""
    decades = range(int(np.floor(np.log10(vmin))), int(np.ceil(np.log10(vmax))) + 1)
    ticks = [m * 10.0**e for e in decades for m in (1.0, 2.0, 5.0)]
    inside = [t for t in ticks if vmin <= t <= vmax]
    return np.asarray(inside or [vmin, vmax])


def _linear_ticks(vmin: float, vmax: float, n: int = 5) -> np.ndarray:
    """About ``n`` ticks at multiples of 1, 2 or 5 times a power of ten inside the range."""
    span = vmax - vmin
    if not span > 0:
        return np.asarray([vmin])
    raw = span / n
    mag = 10.0 ** np.floor(np.log10(raw))
    step = next(m * mag for m in (1.0, 2.0, 5.0, 10.0) if m * mag >= raw)
    first = np.ceil(vmin / step - 1e-9) * step
    ticks = np.arange(first, vmax + 1e-9 * span, step)
    return np.round(ticks / step) * step + 0.0  # no 0.30000000000000004, no -0


def box_plot_geometry(
    series: Sequence[tuple[str, np.ndarray]], vmin: float, vmax: float, *, log: bool = False
) -> dict[str, list]:
    """Line strips, points and labels of a box plot in drawing coordinates.

    Drawing coordinates: x to the right, y *down* (Rerun's 2D convention), the value ``v``
    at ``y = -H (v - vmin) / (vmax - vmin)`` with ``H`` = 100 units, series ``i`` centred at
    ``x = 12 i``. With ``log`` the axis is logarithmic (``log10 v`` in place of ``v``, ticks at
    1, 2 and 5 of each decade; values <= 0 are left out), for values spanning decades.

    Returns:
        ``{"strips", "strip_colors", "points", "point_colors", "labels", "label_pos",
        "ticks", "tick_pos"}``.
    """
    f = np.log10 if log else (lambda v: v)
    lo, hi = float(f(vmin)), float(f(vmax))
    span = hi - lo if hi > lo else 1.0

    def y(v: float) -> float:
        return -BOX_HEIGHT * (float(f(v)) - lo) / span

    strips: list[np.ndarray] = []
    strip_colors: list[tuple[int, int, int]] = []
    points: list[tuple[float, float]] = []
    point_colors: list[tuple[int, int, int]] = []
    labels: list[str] = []
    label_pos: list[tuple[float, float]] = []
    for i, (label, values) in enumerate(series):
        v = np.asarray(values, dtype=np.float64)
        v = v[np.isfinite(v) & (v > 0)] if log else v[np.isfinite(v)]
        x = BOX_PITCH * i
        color = SERIES_COLORS[i % len(SERIES_COLORS)]
        labels.append(label)
        label_pos.append((x, 8.0 + 8.0 * (i % 2)))  # staggered: long names do not overlap
        if v.size == 0:
            continue
        p5, p25, p50, p75, p95 = np.percentile(v, [5, 25, 50, 75, 95])
        h = _BOX / 2
        strips.append(
            np.array(
                [
                    [x - h, y(p25)],
                    [x + h, y(p25)],
                    [x + h, y(p75)],
                    [x - h, y(p75)],
                    [x - h, y(p25)],
                ]
            )
        )
        strips.append(np.array([[x - h, y(p50)], [x + h, y(p50)]]))
        strips.append(np.array([[x, y(p75)], [x, y(p95)]]))
        strips.append(np.array([[x, y(p25)], [x, y(p5)]]))
        strips.append(np.array([[x - h / 2, y(p95)], [x + h / 2, y(p95)]]))
        strips.append(np.array([[x - h / 2, y(p5)], [x + h / 2, y(p5)]]))
        strip_colors += [color] * 6
        outside = v[(v < p5) | (v > p95)]
        points += [(x, y(o)) for o in outside]
        point_colors += [color] * len(outside)
    ticks = _log_ticks(vmin, vmax) if log else _linear_ticks(vmin, vmax)
    left = -BOX_PITCH
    for t in ticks:
        strips.append(np.array([[left, y(t)], [left + 2.0, y(t)]]))
        strip_colors.append((150, 150, 150))
    strips.append(np.array([[left, 0.0], [left, -BOX_HEIGHT]]))
    strip_colors.append((150, 150, 150))
    return {
        "strips": strips,
        "strip_colors": strip_colors,
        "points": points,
        "point_colors": point_colors,
        "labels": labels,
        "label_pos": label_pos,
        "ticks": [f"{t:.4g}" for t in ticks],
        "tick_pos": [(left - 6.0, y(t)) for t in ticks],  # labels centred here stay in view
    }


@dataclass(frozen=True)
class ValueAxis:
    """The value axis shared by a panel's box plot and histograms.

    Attributes:
        vmin, vmax: the axis range, in the metric's unit.
        log: logarithmic (values spanning decades; values <= 0 are not drawn).
    """

    vmin: float
    vmax: float
    log: bool


def value_axis(
    series: Sequence[tuple[str, np.ndarray]], include: Sequence[float] = ()
) -> ValueAxis:
    """The axis of a panel: its values' range, logarithmic when they span decades.

    Values over more than a decade and a half (the uncalibrated robot beside calibrated ones)
    get a log axis, or the large box squashes the rest; errors (non-negative values) start a
    linear axis at zero. ``include``: values the axis must hold too (reference lines).
    """
    finite = [np.asarray(v, float)[np.isfinite(np.asarray(v, float))] for _, v in series]
    extra = np.asarray([float(v) for v in include if np.isfinite(v)], float)
    allv = np.concatenate([f for f in [*finite, extra] if f.size] or [np.zeros(1)])
    vmin, vmax = float(allv.min()), float(allv.max())
    log = vmin > 0 and vmax > 30.0 * vmin
    if not log and vmin >= 0 and vmin < 0.25 * vmax:
        vmin = 0.0
    if vmax <= vmin:
        vmax = vmin + (abs(vmin) * 0.1 or 1.0)
    return ValueAxis(vmin, vmax, log)


def bin_edges(axis: ValueAxis, bins: int) -> np.ndarray:
    """``bins + 1`` edges over the axis: log-spaced on a log axis, else evenly spaced."""
    if axis.log:
        edges = np.logspace(np.log10(axis.vmin), np.log10(axis.vmax), bins + 1)
        edges[[0, -1]] = axis.vmin, axis.vmax  # 10**log10(v) can miss v: the extremes stay in
        return edges
    return np.linspace(axis.vmin, axis.vmax, bins + 1)


_HIST_W = 160.0  # drawing units spanned by the histograms' value axis
_ROW = 20.0  # height of one histogram row (the panel's tallest bar)
_GAP = 10.0  # between rows: room for the row's label


def _fmt(v: float, digits: int = 3) -> str:
    """``digits`` significant digits; whole numbers from 1000 up to 1e6 (1764, not 1.76e+03)."""
    if v != 0 and 1e3 <= abs(v) < 1e6:
        return f"{v:.0f}"
    return f"{v:.{digits}g}"


def histogram_geometry(
    series: Sequence[tuple[str, np.ndarray]], axis: ValueAxis, edges: np.ndarray, unit: str
) -> dict[str, list]:
    """Step-outline histograms, one row per series, over one labelled value axis.

    Drawing coordinates: x to the right, y down; the value ``v`` at ``x = W (v - vmin) /
    (vmax - vmin)`` (``log10 v`` on a log axis) with ``W`` = 160 units; series ``i``'s row has
    its baseline at ``y = 30 i + 20`` and its bars rise up to 20 units for the panel's tallest
    bin, so rows compare. Above each row its label: the series name, its number of values and
    its median; below the last row the value axis, ticks labelled with ``unit``, and a faint
    grid line per tick through every row.

    Returns:
        ``{"outlines": [one strip per series], "grid", "axis", "labels", "label_pos",
        "ticks", "tick_pos", "peak"}`` (``peak``: ``[the tallest bin's count]``).
    """
    f = np.log10 if axis.log else (lambda v: v)
    lo, hi = float(f(axis.vmin)), float(f(axis.vmax))

    def x(v: float) -> float:
        return _HIST_W * (float(f(v)) - lo) / (hi - lo)

    counts = [histogram(v, edges) for _, v in series]
    peak = max([int(c.max()) for c in counts if c.size] + [1])
    outlines: list[np.ndarray] = []
    labels: list[str] = []
    label_pos: list[tuple[float, float]] = []
    for i, ((label, values), c) in enumerate(zip(series, counts, strict=True)):
        base = i * (_ROW + _GAP) + _ROW
        tops = base - _ROW * c / peak
        pts = [(x(edges[0]), base)]
        for j in range(len(c)):
            pts += [(x(edges[j]), tops[j]), (x(edges[j + 1]), tops[j])]
        pts.append((x(edges[-1]), base))
        outlines.append(np.asarray(pts))
        v = np.asarray(values, float)
        v = v[np.isfinite(v)]
        hidden = int(np.sum(v <= 0)) if axis.log else 0
        text = f"{label}: {v.size} trials"
        if v.size:
            text += f", median {_fmt(float(np.median(v)))} {unit}".rstrip()
        if hidden:
            text += f" ({hidden} <= 0 not shown)"
        labels.append(text)
        # Rerun draws a label below its point: the label fills the gap above the row
        label_pos.append((0.5 * _HIST_W, base - _ROW - 0.9 * _GAP))
    bottom = len(series) * (_ROW + _GAP) - _GAP + 2.0
    ticks = _log_ticks(axis.vmin, axis.vmax) if axis.log else _linear_ticks(axis.vmin, axis.vmax)
    grid = [np.array([[x(t), 0.0], [x(t), bottom]]) for t in ticks]
    axis_strips = [np.array([[0.0, bottom], [_HIST_W, bottom]])]
    axis_strips += [np.array([[x(t), bottom], [x(t), bottom + 2.0]]) for t in ticks]
    return {
        "outlines": outlines,
        "grid": grid,
        "axis": axis_strips,
        "labels": labels,
        "label_pos": label_pos,
        "ticks": [f"{_fmt(t, 4)} {unit}".rstrip() for t in ticks],
        "tick_pos": [(x(t), bottom + 6.0) for t in ticks],
        "peak": [peak],
    }


def histogram_bounds(n_series: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """``(x_range, y_range)`` of the histograms' drawing, with room for every label.

    Below the value axis: its tick labels, the reference lines' labels and the axis title
    (:func:`axis_title_positions`).
    """
    bottom = n_series * (_ROW + _GAP) + 34.0
    return (-12.0, _HIST_W + 12.0), (-_GAP, bottom)


def box_plot_bounds(
    n_series: int, with_references: bool = False
) -> tuple[tuple[float, float], tuple[float, float]]:
    """``(x_range, y_range)`` of a box plot's drawing, its labels included.

    The axis, its tick labels and title, the boxes, their names and the groups' title, and the
    reference lines' labels if any. Tight bounds draw the boxes as large as the view allows
    (Rerun's automatic bounds leave a wide margin).
    """
    right = BOX_PITCH * (max(n_series, 1) - 0.5)
    if with_references:
        right += 0.5 * BOX_PITCH + 24.0
    return (-2.8 * BOX_PITCH, right + 4.0), (-BOX_HEIGHT - 20.0, 40.0)


def _hist_bottom(n_series: int) -> float:
    """The y of the histograms' value axis (drawing units, y down)."""
    return n_series * (_ROW + _GAP) - _GAP + 2.0


def axis_title_positions(n_series: int) -> dict[str, tuple[float, float]]:
    """Where the axis titles go (drawing units; Rerun draws a label centred below its point).

    ``box_value``: above the box plot's value axis; ``box_groups``: under the series names;
    ``hist_value``: under the histograms' tick labels and reference labels.
    """
    return {
        "box_value": (-BOX_PITCH, -BOX_HEIGHT - 12.0),
        "box_groups": (BOX_PITCH * 0.5 * max(n_series - 1, 0), 30.0),
        "hist_value": (0.5 * _HIST_W, _hist_bottom(n_series) + 22.0),
    }


def reference_geometry(
    references: Sequence[tuple[float, str]], axis: ValueAxis, n_series: int
) -> dict[str, list]:
    """Labelled reference lines at fixed values, in both plots' drawing coordinates.

    In the box plot a horizontal line at each value across every box, its label right of the
    last box; in the histograms a vertical line at each value through every row, its label
    under the axis's tick labels. References outside the axis (or <= 0 on a log axis) are
    left out.

    Returns:
        ``{"values", "labels", "box_strips", "box_label_pos", "hist_strips",
        "hist_label_pos"}``, one entry per reference drawn.
    """
    f = np.log10 if axis.log else (lambda v: v)
    lo, hi = float(f(axis.vmin)), float(f(axis.vmax))
    span = hi - lo if hi > lo else 1.0
    right = BOX_PITCH * (max(n_series, 1) - 0.5)
    bottom = _hist_bottom(n_series)
    out: dict[str, list] = {k: [] for k in ("values", "labels", "box_strips", "box_label_pos")}
    out |= {"hist_strips": [], "hist_label_pos": []}
    for i, (value, label) in enumerate(references):
        v = float(value)
        if not (axis.vmin <= v <= axis.vmax) or (axis.log and v <= 0):
            continue
        t = (float(f(v)) - lo) / span
        y = -BOX_HEIGHT * t
        xh = _HIST_W * t
        out["values"].append(v)
        out["labels"].append(label)
        out["box_strips"].append(np.array([[-BOX_PITCH, y], [right, y]]))
        # the label's point a little above the line: its text (drawn below the point) sits on it
        out["box_label_pos"].append((right + 0.5 * BOX_PITCH + 10.0, y - 2.0))
        out["hist_strips"].append(np.array([[xh, -0.5 * _GAP], [xh, bottom]]))
        out["hist_label_pos"].append((xh, bottom + 12.0 + 4.0 * (i % 2)))
    return out


def bins_markdown(
    series: Sequence[tuple[str, np.ndarray]], edges: np.ndarray, unit: str, title: str
) -> str:
    """The histograms as a markdown table: each bin's edges and every series' count in it."""
    u = f" / {unit}" if unit else ""
    names = [label for label, _ in series]
    counts = [histogram(v, edges) for _, v in series]
    lines = [
        f"**{title}**: trials per bin (the histograms' numbers)",
        "",
        f"| from{u} | to{u} | " + " | ".join(names) + " |",
        "|---:|---:|" + "---:|" * len(names),
    ]
    for j in range(len(edges) - 1):
        cells = " | ".join(str(int(c[j])) for c in counts)
        lines.append(f"| {edges[j]:.4g} | {edges[j + 1]:.4g} | {cells} |")
    return "\n".join(lines) + "\n"
