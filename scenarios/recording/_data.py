"""Generic data and view layout in a Rerun recording: points, residual arrows, text, series, views.

Part of the recording helpers (conventions in :mod:`scenarios.recording`, the public path of
every name here): point clouds (:func:`log_points`), residual arrows coloured by size
(:func:`log_arrows`), markdown documents (:func:`log_markdown`), a scalar series' legend
(:func:`log_series_style`), short labels in the 3D scene (:func:`log_label`), and the
blueprint pieces (:func:`cell_view`, :func:`hidden_entities`).

Colours: :func:`magnitude_colors` maps a non-negative size to green (0), yellow (vmax/2) and red
(>= vmax), for residual arrows coloured by size; :func:`color_key` is the legend of that scale
(what the colours mean, with the unit), for a recording's ``legend`` document.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from numpy.typing import ArrayLike, NDArray

from scenarios.errors import ScenarioInputError

__all__ = [
    "LABEL_COLOR",
    "cell_view",
    "color_key",
    "hidden_entities",
    "log_arrows",
    "log_label",
    "log_markdown",
    "log_points",
    "log_series_style",
    "magnitude_colors",
]


def magnitude_colors(values: ArrayLike, vmax: float) -> NDArray[np.uint8]:
    """RGBA colours for sizes: green at 0, yellow at ``vmax / 2``, red at and above ``vmax``.

    Args:
        values: ``(N,)`` non-negative sizes (any unit, the same as ``vmax``).
        vmax: the size shown in full red; must be positive.

    Returns:
        ``(N, 4)`` uint8 colours.
    """
    if not vmax > 0:
        raise ScenarioInputError(f"vmax must be positive (the size shown as full red), got {vmax}")
    t = np.clip(np.asarray(values, dtype=np.float64) / vmax, 0.0, 1.0)
    red = np.clip(2.0 * t, 0.0, 1.0)
    green = np.clip(2.0 * (1.0 - t), 0.0, 1.0)
    rgb = np.stack([red, green * 0.85, np.full_like(t, 0.1)], axis=-1)
    return np.concatenate(
        [(rgb * 255).round().astype(np.uint8), np.full((t.size, 1), 255, np.uint8)], axis=-1
    )


def color_key(quantity: str, vmax: float, unit: str, *, scale: float = 1.0) -> str:
    """One line saying what :func:`magnitude_colors` means: ``quantity`` from 0 to ``vmax``.

    Args:
        quantity: what is coloured, e.g. ``"arrow colour: |residual|"``.
        vmax: the size drawn full red, in the recording's unit (metres).
        unit: the unit the key is written in (``"mm"``).
        scale: ``unit`` per recording unit (1000 for metres to mm).

    Returns:
        ``"arrow colour: |residual| green 0 .. yellow 0.1 .. red >= 0.2 mm"``.
    """
    if not vmax > 0:
        raise ScenarioInputError(f"vmax must be positive (the size shown as full red), got {vmax}")
    top = vmax * scale
    return f"{quantity} green 0 .. yellow {top / 2:.3g} .. red >= {top:.3g} {unit}"


#: The colour of a scene label's anchor point (white: readable on the dark background).
LABEL_COLOR: tuple[int, int, int] = (235, 235, 235)


def log_label(
    rec: rr.RecordingStream,
    path: str,
    positions: ArrayLike,
    labels: Sequence[str],
    *,
    color: tuple[int, int, int] = LABEL_COLOR,
    radius: float = 0.006,
) -> None:
    """Short text labels in the 3D scene, each on a small point (static).

    Rerun draws a label under its point: place the points beside or above what they name (not
    on it), so the text does not cover the data.

    Args:
        rec: the recording.
        path: the entity, e.g. ``"world/tracker/label"`` (in its parent's frame).
        positions: ``(N, 3)`` anchor points, metres, in the entity's frame.
        labels: ``N`` short texts.
        color: the points' and labels' colour.
        radius: the points' radius, metres.
    """
    p = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    if len(labels) != len(p):
        raise ScenarioInputError(f"{len(labels)} labels for {len(p)} label positions")
    rec.log(
        path,
        rr.Points3D(p, colors=[color], radii=[radius], labels=list(labels), show_labels=True),
        static=True,
    )


def log_points(
    rec: rr.RecordingStream,
    path: str,
    points: ArrayLike,
    *,
    color: tuple[int, int, int],
    radius: float = 0.004,
    labels: Sequence[str] | None = None,
    static: bool = True,
) -> None:
    """Log an ``(N, 3)`` point cloud (metres) with one colour; NaN rows are dropped."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    ok = np.all(np.isfinite(p), axis=1)
    rec.log(
        path,
        rr.Points3D(
            p[ok],
            colors=[color],
            radii=[radius],
            labels=None if labels is None else [s for s, k in zip(labels, ok, strict=True) if k],
            show_labels=False,
        ),
        static=static,
    )


def log_arrows(
    rec: rr.RecordingStream,
    path: str,
    origins: ArrayLike,
    vectors: ArrayLike,
    *,
    magnify: float,
    vmax: float,
    radius: float = 0.002,
    static: bool = True,
) -> None:
    """Log residual arrows magnified by ``magnify`` and coloured by true size (see module doc).

    Args:
        rec: the recording.
        path: entity path.
        origins: ``(N, 3)`` arrow tails, metres.
        vectors: ``(N, 3)`` residual vectors, metres (unmagnified); NaN rows are dropped.
        magnify: drawn length = ``magnify`` times the residual.
        vmax: the residual size (metres) drawn full red.
        radius: arrow shaft radius, metres.
        static: log once for all times.
    """
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    v = np.asarray(vectors, dtype=np.float64).reshape(-1, 3)
    ok = np.all(np.isfinite(v), axis=1) & np.all(np.isfinite(o), axis=1)
    norms = np.linalg.norm(v[ok], axis=1)
    rec.log(
        path,
        rr.Arrows3D(
            origins=o[ok],
            vectors=v[ok] * magnify,
            colors=magnitude_colors(norms, vmax),
            radii=[radius],
        ),
        static=static,
    )


def log_markdown(rec: rr.RecordingStream, path: str, text: str) -> None:
    """Log a markdown document (static)."""
    rec.log(path, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)


def log_series_style(
    rec: rr.RecordingStream, path: str, name: str, color: tuple[int, int, int]
) -> None:
    """Give a scalar series a legend name and colour (logged static, Rerun 0.41's way)."""
    rec.log(path, rr.SeriesLines(colors=[color], names=[name], widths=[2.0]), static=True)


def hidden_entities(paths: Sequence[str]) -> dict[str, rrb.EntityBehavior]:
    """Blueprint overrides that hide ``paths`` at start; they stay switchable in the tree."""
    return {p: rrb.EntityBehavior(visible=False) for p in paths}


def cell_view(
    name: str,
    *,
    eye: tuple[float, float, float],
    look_at: tuple[float, float, float],
    origin: str = "world",
    contents: Sequence[str] | None = None,
    hidden: Sequence[str] = (),
) -> rrb.Spatial3DView:
    """A 3D view of the cell with a chosen eye (world frame, z up) and entities hidden at start.

    Args:
        name: the view's title (say the frame and units, e.g. ``"Cell, world frame (m)"``).
        eye: eye position, metres.
        look_at: point looked at, metres.
        origin: the view's origin entity.
        contents: entity queries (``"+ /world/cube/**"``); default everything under origin.
        hidden: entity paths switched off at start (:func:`hidden_entities`).
    """
    return rrb.Spatial3DView(
        origin=origin,
        contents="$origin/**" if contents is None else list(contents),
        name=name,
        overrides=hidden_entities(hidden),
        eye_controls=rrb.EyeControls3D(position=eye, look_target=look_at, eye_up=(0, 0, 1)),
    )
