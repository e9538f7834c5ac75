"""The ``shapedesign`` command line (:mod:`.app` declares the commands).

The parts, one job each: :mod:`.errors` (exit codes, bad input), :mod:`.inputs` (shaper files,
the shipped problems), :mod:`.problem_kind` (what a problem kind does), :mod:`.kinds` (one
handler per problem kind: shaper, command, tune), :mod:`.reports` (console
tables), :mod:`.output` (consoles, atomic JSON and figures); :mod:`.sweep` and :mod:`.measure`
add the sweep, tune and identify commands, :mod:`.serve` the tuning page.
"""

from . import measure, serve, sweep  # noqa: F401  (their commands join the app)
from .app import app, main
from .errors import InputError
from .inputs import find_problems_dir

__all__ = ["app", "main", "InputError", "find_problems_dir"]
