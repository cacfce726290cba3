"""Progress bars for long work (rate and ETA), silent when not wanted."""

from __future__ import annotations

import sys
from typing import Any


class _Quiet:
    """What a disabled bar is: counts, draws nothing (and tqdm is not imported, 40 ms
    of a run's start-up that shows no bar)."""

    disable = True

    def __init__(self, total: float, initial: float = 0, **_: Any) -> None:
        self.total = total
        self.n = initial

    def update(self, n: float = 1) -> None:
        self.n += n

    def refresh(self) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self) -> _Quiet:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def progress_bar(total: float, desc: str, unit: str, enabled: bool | None = None, **kw: Any):
    """A tqdm bar on stderr; ``enabled=None`` shows it only on a terminal (a disabled
    bar draws nothing; its ``disable`` is true)."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return _Quiet(total, **kw)
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True, **kw)
