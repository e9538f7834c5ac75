"""The tune's report: its table and figure (from :mod:`.display`).

The ``shapedesign tune`` command's glue over the ``kind: tune`` handler lives with the command
line (:mod:`shapedesign.cli.measure`): a room imports only its own and lower rooms.
"""

from __future__ import annotations

from .display import tune_figure, tune_table

__all__ = ["tune_table", "tune_figure"]
