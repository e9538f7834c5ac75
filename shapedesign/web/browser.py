"""Driving the page from a script or a test: Debian's headless Chromium and its launch flags.

Nothing here is needed to serve the page; ``tests/test_web_browser.py`` and
``benchmarks/web.py`` launch the browser with these (through Playwright, never a browser
download of its own).
"""

from __future__ import annotations

import shutil
from pathlib import Path

__all__ = ["CHROMIUM_FLAGS", "chromium_path"]

#: Flags with which Debian's Chromium runs headless in a container, as root, with no network:
#: no sandbox (root), no GPU, and none of the background fetches a first run would try.
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def chromium_path() -> Path | None:
    """Debian's ``chromium`` (``apt-get install -y chromium chromium-driver``), or ``None``."""
    found = shutil.which("chromium") or "/usr/bin/chromium"
    return Path(found) if Path(found).is_file() else None
