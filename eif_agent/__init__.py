"""eif-agent: embodied instruction following in unknown houses.

The package is layered (see ``docs/ARCHITECTURE`` in the README): environments
at the bottom, then perception, mapping, models, tools, graphs and evaluation.
Lower layers never import higher ones; CI checks this with import-linter.
"""

__version__ = "0.1.0"
