"""Writing recordings atomically (temporary file in the same folder, then rename)."""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import HorolabError
from ..io import atomic_path, check_writable

_EXTENSIONS = {".wav": "WAV", ".flac": "FLAC", ".aif": "AIFF", ".aiff": "AIFF", ".ogg": "OGG"}


@dataclass(frozen=True)
class WrittenAudio:
    """What :func:`write_wav` wrote: the file, its frames and how many samples were clipped."""

    path: Path
    frames: int
    sample_rate_hz: int
    subtype: str
    clipped_samples: int


def audio_format(path: str | os.PathLike[str], subtype: str) -> str:
    """The libsndfile format for ``path``'s extension, checked against ``subtype``."""
    import soundfile as sf

    ext = Path(path).suffix.lower()
    fmt = _EXTENSIONS.get(ext)
    if fmt is None:
        raise HorolabError(
            f"{path}: unknown audio file extension {ext or '(none)'}; use one of "
            f"{', '.join(sorted(_EXTENSIONS))}"
        )
    if not sf.check_format(fmt, subtype):
        allowed = ", ".join(sorted(sf.available_subtypes(fmt)))
        raise HorolabError(f"sample format {subtype} is not allowed in {fmt} files ({allowed})")
    return fmt


def write_wav(
    path: str | os.PathLike[str],
    samples: np.ndarray | Iterable[np.ndarray],
    sample_rate_hz: int,
    subtype: str = "PCM_16",
    force: bool = False,
) -> WrittenAudio:
    """Write mono ``samples`` (an array, or an iterable of blocks) to ``path``, atomically.

    The format follows the extension (.wav, .flac, .aiff, .ogg); ``subtype`` is the
    sample encoding (PCM_16, PCM_24, FLOAT, ...). Samples beyond ±1 are clipped for
    integer encodings and counted. An existing file is replaced only with ``force``.
    """
    import soundfile as sf

    p = check_writable(path, force)
    fmt = audio_format(p, subtype)
    blocks = [samples] if isinstance(samples, np.ndarray) else samples
    integer = subtype.startswith("PCM") or subtype in ("ULAW", "ALAW")
    frames = clipped = 0
    with atomic_path(p) as tmp:
        with sf.SoundFile(
            str(tmp), "w", samplerate=int(sample_rate_hz), channels=1, subtype=subtype, format=fmt
        ) as fh:
            for block in blocks:
                x = np.asarray(block, dtype=np.float64)
                if integer:
                    over = np.abs(x) > 1.0
                    if over.any():
                        clipped += int(over.sum())
                        x = np.clip(x, -1.0, 1.0)
                fh.write(x)
                frames += x.size
    return WrittenAudio(p, frames, int(sample_rate_hz), subtype, clipped)
