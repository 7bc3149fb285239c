"""The seed's figures reproduced from the studio's own computation (``studio figures``).

- :mod:`studio.figures.base` — :class:`FigureInfo` (caption, equations, errata note) and
  :class:`FigureContext` (the design and the shared seed-6.3 run).
- :mod:`studio.figures.airframe`, :mod:`~studio.figures.constraints`,
  :mod:`~studio.figures.efficiency`, :mod:`~studio.figures.simulation` — one pure builder per
  figure returning a plotly Figure.
- :mod:`studio.figures.registry` — ``FIGURES``: every figure in the seed's order.
- :mod:`studio.figures.render` — HTML/SVG/PNG bytes and the index page (no file writing).
"""
