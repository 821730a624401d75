"""Labelled bar charts of AP and RP per point, as 2D geometry (numpy only, no Rerun).

Rerun's bar chart draws index ticks without labels and its views carry no axis titles, so the
two charts of the recording are drawn here: one bar per point (thick line strips), the point's
name under its bar, its value above it, a value axis with ticks labelled in the unit, the axis
title, and an optional reference line (the data sheet's RP). Drawing coordinates: x to the
right, y *down* (Rerun's 2D convention), the value ``v`` at ``y = -HEIGHT v / vmax``.
:mod:`scenarios.iso9283.recording` logs them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["HEIGHT", "PITCH", "BarChart", "bar_chart"]

HEIGHT = 100.0  # drawing units spanned by the value axis
PITCH = 24.0  # drawing units between bars
BAR_HALF_WIDTH = 6.0


@dataclass(frozen=True)
class BarChart:
    """The geometry of one chart (drawing coordinates, see the module docstring).

    Attributes:
        bars: one ``[[x, 0], [x, y]]`` strip per bar.
        names, name_pos: the bars' names and where they go (under the bars).
        values, value_pos: the bars' value labels and where they go (above the bars).
        axis: the value axis and the baseline, strips.
        ticks, tick_pos: the tick labels (``"0.5"``) and their positions left of the axis.
        tick_marks: short strips at the ticks.
        title, title_pos: the axis title (``"AP / mm"``) above the value axis.
        reference: the reference line's strip, or empty.
        reference_label, reference_pos: its label and position (right of the bars).
        bounds: ``((xmin, xmax), (ymin, ymax))`` that hold everything, for the view.
    """

    bars: list[list[tuple[float, float]]]
    names: list[str]
    name_pos: list[tuple[float, float]]
    values: list[str]
    value_pos: list[tuple[float, float]]
    axis: list[list[tuple[float, float]]]
    ticks: list[str]
    tick_pos: list[tuple[float, float]]
    tick_marks: list[list[tuple[float, float]]]
    title: str
    title_pos: tuple[float, float]
    reference: list[list[tuple[float, float]]] = field(default_factory=list)
    reference_label: str = ""
    reference_pos: tuple[float, float] = (0.0, 0.0)
    bounds: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 1.0), (0.0, 1.0))


def _ticks(vmax: float, n: int = 5) -> np.ndarray:
    """Ticks from 0 at a step of 1, 2 or 5 times a power of ten, about ``n`` of them."""
    raw = vmax / n
    mag = 10.0 ** np.floor(np.log10(raw))
    step = next(m * mag for m in (1.0, 2.0, 5.0, 10.0) if m * mag >= raw)
    ticks = np.arange(0.0, vmax + 1e-9 * vmax, step)
    return np.round(ticks / step) * step + 0.0


def bar_chart(
    names: Sequence[str],
    values: Sequence[float],
    *,
    title: str,
    unit: str,
    value_format: str = ".3f",
    reference: float | None = None,
    reference_label: str = "",
) -> BarChart:
    """The geometry of a bar chart of non-negative ``values`` (one bar per name).

    Args:
        names: the bars' names (``"P1"`` ...).
        values: the bars' values, in ``unit``.
        title: the value axis' title (``"AP / mm"``).
        unit: the values' unit (the axis title names it; the value labels are bare numbers).
        value_format: the format of the value labels.
        reference: a value drawn as a horizontal line across the chart (``None``: none).
        reference_label: that line's label.
    """
    v = np.asarray(values, dtype=np.float64)
    top = max(float(np.max(v)) if v.size else 0.0, reference or 0.0)
    ticks = _ticks(top * 1.2 if top > 0 else 1.0)
    vmax = float(ticks[-1]) if ticks[-1] >= top * 1.1 else float(top * 1.2)

    def y(value: float) -> float:
        return -HEIGHT * value / vmax

    xs = [PITCH * (k + 1) for k in range(len(v))]
    right = PITCH * (len(v) + 1)
    left = PITCH * 0.25
    # a strip's round caps reach BAR_HALF_WIDTH past its ends: end the strips that much short,
    # so the bar's top is at its value and its foot on the baseline
    r = min(BAR_HALF_WIDTH, HEIGHT * 0.02)
    bars = [
        [(x, -min(r, -0.5 * y(val))), (x, y(val) + min(r, -0.5 * y(val)))]
        for x, val in zip(xs, v, strict=True)
    ]
    chart = BarChart(
        bars=bars,
        names=list(names),
        name_pos=[(x, 7.0) for x in xs],
        values=[f"{val:{value_format}}" for val in v],
        value_pos=[(x, y(val) - 8.0) for x, val in zip(xs, v, strict=True)],
        axis=[[(left, 0.0), (left, -HEIGHT)], [(left, 0.0), (right, 0.0)]],
        ticks=[f"{t:g}" for t in ticks],
        tick_pos=[(left - 8.0, y(t)) for t in ticks],
        tick_marks=[[(left - 2.0, y(t)), (left, y(t))] for t in ticks],
        title=title,
        title_pos=(0.5 * (left + right), -HEIGHT - 12.0),
        bounds=((left - 22.0, right + 56.0), (-HEIGHT - 20.0, 20.0)),
    )
    if reference is None:
        return chart
    return BarChart(
        **{
            **chart.__dict__,
            "reference": [[(left, y(reference)), (right, y(reference))]],
            "reference_label": reference_label,
            "reference_pos": (right + 30.0, y(reference)),
        }
    )
