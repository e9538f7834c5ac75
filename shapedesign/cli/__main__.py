"""``python -m shapedesign.cli``: the ``shapedesign`` command line."""

from .app import main

raise SystemExit(main())
