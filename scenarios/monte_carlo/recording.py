"""The Monte Carlo recording: box plots and histograms per method, and the summary as text.

Layout (the default blueprint, one tab per panel, the summary last; it opens on the first
panel's plots):

* ``summary``: the printed summary tables as a markdown document.
* one tab per panel (for example "true translation error, tracker"): on the left a box plot of
  every method, drawn in a 2D view with ``rr.LineStrips2D`` (Rerun has no box-plot archetype):
  the box spans the 25th to 75th percentile, the thick bar inside is the median, the whiskers
  reach the 5th and 95th percentiles and the dots beyond them are the single trials outside
  that range; the value axis points up, with labelled ticks in the metric's unit. On the right
  the histograms, also drawn in a 2D view (Rerun's bar chart labels its bars by index only):
  one step outline per method, stacked in rows over one value axis whose ticks are labelled in
  the metric's unit, with one set of bins for the whole panel (so the rows compare) and one
  count scale (the view's title names the tallest bin). Values spanning more than a decade
  and a half get a log axis and log-spaced bins in both plots. Beside the histograms, a tab
  ``bins (table)`` lists every bin's edges and each method's count.
* Both plots carry axis titles with the unit (the box plot's value axis and its groups, the
  histograms' value axis), and a panel's reference lines (the crossover study's 1 = no
  difference and the paper's 0.459) are drawn across the boxes and through the histograms,
  labelled.

Entity paths: ``summary``, ``boxplots/<panel>`` (``boxes``, ``outliers``, ``methods``,
``ticks``, ``axis_titles``, ``references``), ``histograms/<panel>/<series>`` (one row),
``histograms/<panel>/x_axis`` (``grid``, ``line``, ``ticks``, ``title``),
``histograms/<panel>/references``, ``bins/<panel>``. The drawing is static (no timeline): a Monte
Carlo summary has no time. The geometry is :mod:`scenarios.monte_carlo.plot_geometry`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from scenarios.monte_carlo.plot_geometry import (
    BOX_HEIGHT,
    BOX_PITCH,
    SERIES_COLORS,
    ValueAxis,
    axis_title_positions,
    bin_edges,
    bins_markdown,
    box_plot_bounds,
    box_plot_geometry,
    histogram_bounds,
    histogram_geometry,
    reference_geometry,
    value_axis,
)
from scenarios.recording import close_recording, open_recording

__all__ = ["Panel", "write_recording"]


@dataclass(frozen=True)
class Panel:
    """One box plot and its histograms.

    Attributes:
        name: entity-path-safe identifier.
        title: what the tab says (metric and group, with the unit).
        unit: the values' unit (tick labels).
        series: ``(label, values)`` per method; NaN values are left out.
        quantity: the value axis's title without the unit (default: the title up to its
            first comma or parenthesis).
        groups: what the series are, the box plot's horizontal axis title.
        references: ``(value, label)`` lines drawn across the plots (in ``unit``).
    """

    name: str
    title: str
    unit: str
    series: tuple[tuple[str, np.ndarray], ...]
    quantity: str = ""
    groups: str = "method"
    references: tuple[tuple[float, str], ...] = ()

    def axis_title(self) -> str:
        """The value axis's title with its unit (``"true translation error (mm)"``)."""
        q = self.quantity or re.split(r"[,(]", self.title, maxsplit=1)[0].strip()
        return f"{q} ({self.unit})" if self.unit else f"{q} (ratio, no unit)"

    def axis(self) -> ValueAxis:
        """The panel's value axis, holding its values and its reference lines."""
        return value_axis(self.series, include=[v for v, _ in self.references])


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]+", "_", text).strip("_")


_TITLE_COLOR = (230, 230, 230)
#: Reference lines' colours, in order (first: white-grey, then gold).
_REFERENCE_COLORS = ((210, 210, 210), (255, 200, 0), (0, 200, 200))


def _log_panel(rec: rr.RecordingStream, panel: Panel, bins: int) -> None:
    axis = panel.axis()
    _log_box_plot(rec, panel, axis)
    _log_references(rec, panel, axis)
    edges = bin_edges(axis, bins)
    geo = histogram_geometry(panel.series, axis, edges, panel.unit)
    base = f"histograms/{panel.name}"
    grey = (150, 150, 150)
    rec.log(
        f"{base}/x_axis/grid",
        rr.LineStrips2D(geo["grid"], colors=[(70, 70, 70)], radii=0.15, draw_order=-1.0),
        static=True,
    )
    rec.log(
        f"{base}/x_axis/line", rr.LineStrips2D(geo["axis"], colors=[grey], radii=0.3), static=True
    )
    rec.log(
        f"{base}/x_axis/ticks",
        rr.Points2D(
            geo["tick_pos"],
            labels=geo["ticks"],
            radii=0.01,
            show_labels=True,
            colors=[(200, 200, 200)] * len(geo["ticks"]),
        ),
        static=True,
    )
    rec.log(
        f"{base}/x_axis/title",
        rr.Points2D(
            [axis_title_positions(len(panel.series))["hist_value"]],
            labels=[panel.axis_title()],
            radii=0.01,
            show_labels=True,
            colors=[_TITLE_COLOR],
        ),
        static=True,
    )
    for i, (label, _) in enumerate(panel.series):
        color = SERIES_COLORS[i % len(SERIES_COLORS)]
        rec.log(
            f"{base}/{_safe(label)}",
            rr.LineStrips2D([geo["outlines"][i]], colors=[color], radii=0.5),
            rr.Points2D(
                [geo["label_pos"][i]],
                labels=[geo["labels"][i]],
                radii=0.01,
                show_labels=True,
                colors=[color],
            ),
            static=True,
        )
    rec.log(
        f"bins/{panel.name}",
        rr.TextDocument(
            bins_markdown(panel.series, edges, panel.unit, panel.title),
            media_type=rr.MediaType.MARKDOWN,
        ),
        static=True,
    )


def _log_references(rec: rr.RecordingStream, panel: Panel, axis: ValueAxis) -> None:
    """The panel's reference lines, labelled, in the box plot and the histograms."""
    if not panel.references:
        return
    geo = reference_geometry(panel.references, axis, len(panel.series))
    colors = [_REFERENCE_COLORS[i % len(_REFERENCE_COLORS)] for i in range(len(geo["values"]))]
    for kind, strips, pos, radius in (
        ("boxplots", geo["box_strips"], geo["box_label_pos"], BOX_HEIGHT * 0.003),
        ("histograms", geo["hist_strips"], geo["hist_label_pos"], 0.3),
    ):
        rec.log(
            f"{kind}/{panel.name}/references",
            rr.LineStrips2D(strips, colors=colors, radii=radius, draw_order=-0.5),
            rr.Points2D(pos, labels=geo["labels"], radii=0.01, show_labels=True, colors=colors),
            static=True,
        )


def _log_box_plot(rec: rr.RecordingStream, panel: Panel, axis: ValueAxis) -> None:
    geo = box_plot_geometry(panel.series, axis.vmin, axis.vmax, log=axis.log)
    base = f"boxplots/{panel.name}"
    span = BOX_HEIGHT
    rec.log(
        f"{base}/boxes",
        rr.LineStrips2D(geo["strips"], colors=geo["strip_colors"], radii=span * 0.004),
        static=True,
    )
    if geo["points"]:
        rec.log(
            f"{base}/outliers",
            rr.Points2D(geo["points"], colors=geo["point_colors"], radii=span * 0.006),
            static=True,
        )
    rec.log(
        f"{base}/methods",
        rr.Points2D(
            geo["label_pos"],
            labels=geo["labels"],
            radii=0.01,
            show_labels=True,
            colors=[SERIES_COLORS[i % len(SERIES_COLORS)] for i in range(len(geo["labels"]))],
        ),
        static=True,
    )
    # an invisible point left of the tick labels: the view's automatic bounds then hold them
    rec.log(
        f"{base}/margin",
        rr.Points2D([(-2.5 * BOX_PITCH, -0.5 * BOX_HEIGHT)], colors=[(0, 0, 0, 0)], radii=0.01),
        static=True,
    )
    rec.log(
        f"{base}/ticks",
        rr.Points2D(
            geo["tick_pos"],
            labels=[f"{t} {panel.unit}".rstrip() for t in geo["ticks"]],
            radii=0.01,
            show_labels=True,
            colors=[(200, 200, 200)] * len(geo["ticks"]),
        ),
        static=True,
    )
    pos = axis_title_positions(len(panel.series))
    rec.log(
        f"{base}/axis_titles",
        rr.Points2D(
            [pos["box_value"], pos["box_groups"]],
            labels=[panel.axis_title(), panel.groups],
            radii=0.01,
            show_labels=True,
            colors=[_TITLE_COLOR] * 2,
        ),
        static=True,
    )


def _bounds(n_series: int) -> rrb.VisualBounds2D:
    x_range, y_range = histogram_bounds(n_series)
    return rrb.VisualBounds2D(x_range=x_range, y_range=y_range)


def _box_bounds(panel: Panel) -> rrb.VisualBounds2D:
    x_range, y_range = box_plot_bounds(len(panel.series), bool(panel.references))
    return rrb.VisualBounds2D(x_range=x_range, y_range=y_range)


def _blueprint(panels: Sequence[Panel], active_tab: int = 0, bins: int = 20) -> rrb.Blueprint:
    tabs: list[rrb.Container | rrb.View] = []
    for p in panels:
        unit = f" ({p.unit})" if p.unit else ""
        axis = p.axis()
        peak = histogram_geometry(p.series, axis, bin_edges(axis, bins), p.unit)["peak"][0]
        hist = rrb.Spatial2DView(
            origin=f"histograms/{p.name}",
            name=f"histograms{unit}: row height {peak} trials" + (", log bins" if axis.log else ""),
            visual_bounds=_bounds(len(p.series)),
        )
        table = rrb.TextDocumentView(origin=f"bins/{p.name}", name="bins (table)")
        tabs.append(
            rrb.Horizontal(
                rrb.Spatial2DView(
                    origin=f"boxplots/{p.name}",
                    name=f"box plot{unit}: box 25-75 %, bar median, whiskers 5-95 %",
                    visual_bounds=_box_bounds(p),
                ),
                rrb.Tabs(hist, table, active_tab=0),
                column_shares=[2, 3],
                name=p.title,
            )
        )
    # the plots first (the recording opens on them), the summary tables last
    tabs.append(rrb.TextDocumentView(origin="summary", name="summary (tables)"))
    return rrb.Blueprint(rrb.Tabs(*tabs, active_tab=active_tab), collapse_panels=True)


def write_recording(
    path: Path,
    *,
    app_id: str,
    seed: int,
    panels: Sequence[Panel],
    summary_markdown: str,
    bins: int = 20,
    active_tab: int = 0,
) -> Path | None:
    """Write the Monte Carlo ``.rrd`` (module docstring) and close it.

    Args:
        path: the file.
        app_id: Rerun application id (``monte_carlo_registration`` ...).
        seed: the study's base seed (the recording id).
        panels: the box plots and histograms.
        summary_markdown: the summary tables as markdown.
        bins: histogram bins per panel.
        active_tab: the tab shown first (``i``: panel ``i``; the summary is the last tab).

    Returns:
        ``path``, or ``None`` when the file could not be written (a full disk: a warning said
        so, and the study's other files are written all the same).
    """
    rec = open_recording(app_id, seed, path, blueprint=_blueprint(panels, active_tab, bins))
    try:
        rec.log(
            "summary", rr.TextDocument(summary_markdown, media_type="text/markdown"), static=True
        )
        for p in panels:
            _log_panel(rec, p, bins)
    finally:
        written = close_recording(rec)
    return Path(path) if written else None
