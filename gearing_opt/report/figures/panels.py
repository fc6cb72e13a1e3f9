"""Drawing a report figure into an Axes the caller gives (``Solution.plot(kind, ax=ax)``).

The given Axes is the figure's main (first) panel and its figure the one returned; the other panels of a
multi-panel figure are drawn into a scratch figure that is discarded, so only the main panel reaches the
caller's figure (which is neither resized nor re-laid out).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["panels_into", "is_split", "set_xlabel"]


def panels_into(ax: "Axes", nrows: int) -> tuple["Figure", list["Axes"]]:
    """``(ax's figure, [ax, scratch panels...])``: ``nrows`` panels of which only the first is the caller's."""
    from matplotlib.figure import Figure

    extra = list(Figure().subplots(nrows - 1, 1, squeeze=False)[:, 0]) if nrows > 1 else []
    fig = ax.figure
    root = fig if isinstance(fig, Figure) else fig.figure  # a SubFigure's figure is its root Figure
    assert isinstance(root, Figure)
    return root, [ax, *extra]


def is_split(axes: list["Axes"]) -> bool:
    """True when the panels are not in one figure (:func:`panels_into` with more than one row)."""
    return any(a.figure is not axes[0].figure for a in axes[1:])


def set_xlabel(axes: list["Axes"], text: str) -> None:
    """The x label on the bottom panel, and on the main panel too where the others went to a scratch figure."""
    axes[-1].set_xlabel(text)
    if is_split(axes):
        axes[0].set_xlabel(text)
