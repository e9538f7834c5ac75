"""Ground floor: the package version, here so the command line reads it without importing
the package's ``__init__`` (which loads the command line lazily)."""

__version__ = "0.1.0"
