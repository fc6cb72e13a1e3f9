"""The figures (matplotlib Agg, imported only when figures are drawn): ``section`` (the te/le section's and the
``[[surface]]`` figures), ``wing``, ``panels``, ``pole``; this package re-exports ``section``'s public names."""

from .section import (FIGURE_KINDS, FIGURES, make_figure, render_figures, figure_png, new_figure, SurfaceCurves, deflection_panel,
    hinge_panel, SURFACES_FIGURES, SURFACES_FIGURE_KINDS, make_surfaces_figure, render_surfaces_figures)

__all__ = ["FIGURE_KINDS", "FIGURES", "make_figure", "render_figures", "figure_png", "new_figure", "SurfaceCurves",
           "deflection_panel", "hinge_panel", "SURFACES_FIGURES", "SURFACES_FIGURE_KINDS", "make_surfaces_figure",
           "render_surfaces_figures"]
