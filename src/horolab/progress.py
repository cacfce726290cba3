"""Progress bars for long work (rate and ETA), silent when not wanted."""

from __future__ import annotations

import sys
from typing import Any

from tqdm import tqdm


def progress_bar(total: float, desc: str, unit: str, enabled: bool | None = None, **kw: Any):
    """A tqdm bar on stderr; ``enabled=None`` shows it only on a terminal."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(
        total=total,
        desc=desc,
        unit=unit,
        disable=not enabled,
        file=sys.stderr,
        dynamic_ncols=True,
        **kw,
    )
