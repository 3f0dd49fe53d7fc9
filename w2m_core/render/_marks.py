"""Map marks on a panel: a scale bar in metres and a north arrow."""

from __future__ import annotations

import math

from matplotlib.axes import Axes
from matplotlib.offsetbox import AnchoredOffsetbox, AuxTransformBox, TextArea, VPacker
from matplotlib.patches import Rectangle

from w2m_core.render._style import GID_NORTH_ARROW, GID_SCALE_BAR

__all__ = ["add_north_arrow", "add_scale_bar", "nice_length_m"]


def nice_length_m(span_m: float, fraction: float = 0.2) -> float:
    """A round length (1, 2 or 5 times a power of ten) of about ``fraction`` of ``span_m``.

    >>> nice_length_m(12.0), nice_length_m(30.0), nice_length_m(0.0)
    (2.0, 5.0, 1.0)
    """
    target = span_m * fraction
    if not target > 0 or not math.isfinite(target):
        return 1.0
    p = 10.0 ** math.floor(math.log10(target))
    return max((m * p for m in (1.0, 2.0, 5.0) if m * p <= target), default=p)


def add_scale_bar(ax: Axes, span_m: float) -> AnchoredOffsetbox:
    """A bar of :func:`nice_length_m` metres, labelled, in the lower-left corner of ``ax``.

    ``ax``'s data units must be metres; the artist's gid is ``"scale-bar"``.
    """
    length = nice_length_m(span_m)
    bar = AuxTransformBox(ax.transData)
    bar.add_artist(Rectangle((0.0, 0.0), length, span_m * 0.012, fc="#1b1b1b", ec="none"))
    label = TextArea(f"{length:g} m", textprops={"fontsize": 8})
    box = AnchoredOffsetbox(
        loc="lower left",
        child=VPacker(children=[bar, label], align="center", pad=0, sep=2),
        pad=0.3,
        borderpad=0.4,
        frameon=True,
    )
    box.patch.set_alpha(0.75)
    box.patch.set_edgecolor("none")
    box.set_zorder(8)
    box.set_gid(GID_SCALE_BAR)
    ax.add_artist(box)
    return box


def add_north_arrow(ax: Axes, north_rad: float) -> None:
    """An arrow pointing to true north, labelled "N", in the upper-right corner of ``ax``.

    ``ax`` must have an equal aspect and a square view (the arrow is laid out in axes fractions).
    The arrow's gid is ``"north-arrow"``.

    Parameters
    ----------
    north_rad : direction of north in ``ax``'s data frame, radians counter-clockwise from +x.
    """
    cx, cy, r = 0.88, 0.84, 0.07
    dx, dy = math.cos(north_rad) * r, math.sin(north_rad) * r
    arrow = ax.annotate(
        "",
        xy=(cx + dx, cy + dy),
        xytext=(cx - dx, cy - dy),
        xycoords="axes fraction",
        arrowprops={"arrowstyle": "-|>,head_width=0.35,head_length=0.7", "lw": 1.8, "color": "#1b1b1b"},
        zorder=9,
    )
    arrow.set_gid(GID_NORTH_ARROW)
    ax.text(
        cx + 1.55 * dx,
        cy + 1.55 * dy,
        "N",
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize=10,
        fontweight="bold",
        zorder=9,
        bbox={"boxstyle": "circle,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8},
    )
