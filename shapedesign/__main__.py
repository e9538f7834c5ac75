"""``python -m shapedesign``: the command line, as the ``shapedesign`` script runs it."""

from .cli import main

raise SystemExit(main())
