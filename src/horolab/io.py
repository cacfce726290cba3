"""Reading and writing horolab's files: atomic, never overwriting without ``force``.

Tables are dictionaries of equal-length 1-D numpy arrays, written as CSV (or
Parquet when the file name ends in ``.parquet``). Every result file may carry a
JSON *sidecar* (``<file>.json``) with the full configuration and seed of the run.
"""

from __future__ import annotations

import csv
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import HorolabError, require

if TYPE_CHECKING:
    import numpy as np


def sidecar_path(path: str | os.PathLike[str]) -> Path:
    """The path of the JSON sidecar that accompanies ``path``."""
    p = Path(path)
    return p.with_name(p.name + ".json")


def check_writable(path: str | os.PathLike[str], force: bool) -> Path:
    """Check that ``path`` may be written: its folder exists, and it is new or ``force``."""
    p = Path(path)
    if p.exists() and not force:
        raise HorolabError(f"{p} exists; pass --force to overwrite it")
    if p.exists() and p.is_dir():
        raise HorolabError(f"{p} is a directory, not a file")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise HorolabError(f"folder {parent} does not exist")
    return p


def check_output(
    option: str | None,
    path: str | os.PathLike[str],
    force: bool = False,
    *,
    sidecar: bool = False,
) -> Path:
    """Check, before the long work, that ``path`` (and its sidecar) can be written.

    Beyond :func:`check_writable` (new or ``force``, not a folder, folder exists) a
    temporary file is made and removed in the folder, so that a read-only or
    full file system, a missing permission or a name too long fails now, not after
    the run. ``option`` (``"--out"``; the name first, as in :mod:`horolab.validate`)
    starts the message, which names the path.
    """
    label = f"{option} " if option else ""
    if "\0" in os.fspath(path):
        raise HorolabError(f"{label}{os.fspath(path)!r}: a file name cannot hold a NUL byte")
    p = Path(path)
    try:
        check_writable(p, force)
        if sidecar:
            check_writable(sidecar_path(p), force)
    except HorolabError as exc:
        raise HorolabError(f"{label}{exc}") from None
    except OSError as exc:  # e.g. a name too long to look up
        raise HorolabError(f"{label}{p}: cannot be written ({exc.strerror})") from None
    parent = p.parent if str(p.parent) else Path(".")
    for name in [p.name, sidecar_path(p).name] if sidecar else [p.name]:
        try:
            _probe(parent, f".{name}.")
        except OSError as exc:
            raise HorolabError(f"{label}{p}: cannot write in {parent} ({exc.strerror})") from None
    return p


def _probe(folder: Path, prefix: str) -> None:
    """Make and remove a temporary file in ``folder`` (OSError if that fails)."""
    fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=".tmp", dir=folder)
    os.close(fd)
    os.unlink(tmp)


def check_output_dir(option: str | None, path: str | os.PathLike[str]) -> Path:
    """Check, before the long work, that folder ``path`` exists or can be made, and that
    files can be written in it (the nearest existing folder above it is probed)."""
    label = f"{option} " if option else ""
    if "\0" in os.fspath(path):
        raise HorolabError(f"{label}{os.fspath(path)!r}: a folder name cannot hold a NUL byte")
    p = Path(path)
    try:
        if p.exists() and not p.is_dir():
            raise HorolabError(f"{label}{p}: exists and is not a folder")
        probe = p
        while not probe.exists():
            probe = probe.parent
        if not probe.is_dir():
            raise HorolabError(f"{label}{p}: {probe} is a file, so the folder cannot be made")
        _probe(probe, ".horolab-probe.")
    except OSError as exc:
        raise HorolabError(f"{label}{p}: cannot write there ({exc.strerror})") from None
    return p


def _umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary file beside ``path`` for a writer to fill; on leaving the block it is
    flushed to disk and renamed onto ``path`` (readers see the old file or the whole new
    one, never a part), or removed if the block raised.

    Parameters
    ----------
    path : path-like
        The file to write (already checked with :func:`check_writable`).

    Yields
    ------
    pathlib.Path
        The temporary file (created empty, with the mode a new file gets).
    """
    p = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent or ".")
    os.close(fd)
    try:
        os.chmod(tmp, _umask_mode())  # mkstemp makes it private; use the usual mode
        yield Path(tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, force: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically (:func:`atomic_path`)."""
    p = check_writable(path, force)
    with atomic_path(p) as tmp:
        tmp.write_bytes(data)
    return p


def atomic_write_text(path: str | os.PathLike[str], text: str, force: bool = False) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"), force=force)


def _jsonable(obj: Any) -> Any:
    import numpy as np  # numpy is imported where a command needs it, not by ``--help``

    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [_jsonable(v) for v in obj.tolist()]
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, Path):
        return str(obj)
    return obj


def to_json(obj: Any, indent: int | None = 2) -> str:
    """Serialise ``obj`` to JSON; numpy scalars and arrays become plain numbers, NaN ``null``."""
    return json.dumps(_jsonable(obj), indent=indent, allow_nan=False)


def write_json(path: str | os.PathLike[str], obj: Any, force: bool = False) -> Path:
    """Write ``obj`` as JSON, atomically."""
    return atomic_write_text(path, to_json(obj) + "\n", force=force)


def write_table(
    path: str | os.PathLike[str],
    columns: Mapping[str, np.ndarray],
    force: bool = False,
    sidecar: Mapping[str, Any] | None = None,
) -> Path:
    """Write a table of equal-length columns (CSV, or Parquet for ``.parquet``).

    With ``sidecar`` the mapping is written as JSON to :func:`sidecar_path`; both
    files are checked for overwriting before either is written.
    """
    import numpy as np

    p = check_writable(path, force)
    if sidecar is not None:
        check_writable(sidecar_path(p), force)
    names = list(columns)
    arrays = [np.asarray(columns[n]) for n in names]
    lengths = {a.shape[0] for a in arrays}
    require(len(lengths) <= 1, "table columns must have equal lengths")
    if p.suffix.lower() == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table({n: a for n, a in zip(names, arrays, strict=True)})
        with atomic_path(p) as tmp:
            pq.write_table(table, str(tmp))
    else:
        lines = [",".join(names)]
        n = lengths.pop() if lengths else 0
        fmt = [_formatter(a) for a in arrays]
        for i in range(n):
            lines.append(",".join(f(a[i]) for f, a in zip(fmt, arrays, strict=True)))
        atomic_write_text(p, "\n".join(lines) + "\n", force=force)
    if sidecar is not None:
        write_json(sidecar_path(p), sidecar, force=force)
    return p


def _formatter(a: np.ndarray):
    if a.dtype.kind in "iu":
        return lambda v: str(int(v))
    if a.dtype.kind == "f":
        return lambda v: repr(float(v))
    if a.dtype.kind == "b":
        return lambda v: "1" if v else "0"
    return lambda v: str(v)


def read_table(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """Read a table written by :func:`write_table` (or any CSV with a header row).

    Numeric columns come back as float64 (integers as int64); others as strings.
    A CSV whose first row is numeric is read as one unnamed column ``value``.
    """
    p = Path(path)
    if not p.is_file():
        raise HorolabError(f"{p}: no such file" if not p.exists() else f"{p}: not a file")
    if p.suffix.lower() == ".parquet":
        import pyarrow.parquet as pq

        try:
            table = pq.read_table(p)
        except Exception as exc:  # pyarrow raises several types for bad files
            raise HorolabError(f"{p}: not a readable Parquet file ({exc})") from None
        return {n: table.column(n).to_numpy() for n in table.column_names}
    fast = _read_numeric_csv(p)
    if fast is not None:
        return fast
    try:
        with open(p, newline="", encoding="utf-8") as fh:
            rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    except UnicodeDecodeError:
        raise HorolabError(f"{p}: not a text table (CSV)") from None
    except csv.Error as exc:  # a field beyond csv.field_size_limit(), a NUL byte, ...
        raise HorolabError(f"{p}: not a readable CSV table ({exc})") from None
    except OSError as exc:
        raise HorolabError(f"{p}: cannot be read ({exc.strerror})") from None
    if not rows:
        raise HorolabError(f"{p}: the file is empty")
    header = [h.strip() for h in rows[0]]
    if all(_is_number(h) for h in header):
        names = ["value"] if len(header) == 1 else [f"column{i}" for i in range(len(header))]
        body = rows
    else:
        names = header
        body = rows[1:]
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(names):
        try:
            col = [r[j].strip() for r in body]
        except IndexError:
            raise HorolabError(f"{p}: a row has fewer than {len(names)} fields") from None
        out[name] = _parse_column(col)
    return out


def numeric_column(
    table: Mapping[str, np.ndarray], name: str, where: str | os.PathLike[str]
) -> np.ndarray:
    """Column ``name`` of a table from :func:`read_table` as float64, or a one-line error
    naming the file, the column and the first value that is not a number."""
    import numpy as np

    col = np.asarray(table[name])
    if col.dtype == object or col.dtype.kind in "USb":
        for i, v in enumerate(col):
            if not isinstance(v, (int, float)) and not _is_number(str(v)):
                raise HorolabError(
                    f"{where}: column {name!r} must hold numbers (row {i + 1}: {v!r})"
                )
    try:
        return col.astype(np.float64)
    except (TypeError, ValueError):
        raise HorolabError(f"{where}: column {name!r} must hold numbers") from None


def _read_numeric_csv(p: Path) -> dict[str, np.ndarray] | None:
    """A plain numeric CSV by pyarrow's parser (compiled, multithreaded: a 10⁶-row
    period table in a fraction of a second), with the columns :func:`read_table`'s own
    parser gives; None for anything else (comments, quotes, text, ragged rows, nothing
    to read), which that parser then reads and, where wrong, describes."""
    data = p.read_bytes()
    if not data.strip() or b"#" in data or b'"' in data:
        return None
    try:
        first = data.split(b"\n", 1)[0].decode("utf-8")
    except UnicodeDecodeError:
        return None
    header = [h.strip() for h in first.strip().split(",")]
    numeric_header = all(_is_number(h) for h in header)
    if numeric_header:
        names = ["value"] if len(header) == 1 else [f"column{i}" for i in range(len(header))]
    else:
        names = header
    if len(set(names)) != len(names) or not all(names):
        return None
    import numpy as np
    import pyarrow as pa
    import pyarrow.csv as pacsv

    try:
        table = pacsv.read_csv(
            pa.py_buffer(data),
            read_options=pacsv.ReadOptions(
                column_names=names, skip_rows=0 if numeric_header else 1
            ),
            convert_options=pacsv.ConvertOptions(
                null_values=[""], strings_can_be_null=False, quoted_strings_can_be_null=False
            ),
        )
    except (pa.ArrowInvalid, ValueError):
        return None
    out: dict[str, np.ndarray] = {}
    for name in names:
        col = table.column(name)
        if pa.types.is_integer(col.type) and col.null_count == 0:
            out[name] = col.to_numpy().astype(np.int64, copy=False)
        elif pa.types.is_integer(col.type) or pa.types.is_floating(col.type):
            out[name] = col.to_numpy(zero_copy_only=False).astype(np.float64, copy=False)
        else:
            return None
    if table.num_rows == 0:
        return None
    return out


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def _parse_column(col: list[str]) -> np.ndarray:
    import numpy as np

    if col and all(c.lstrip("-").isdigit() for c in col):
        try:
            return np.array([int(c) for c in col], dtype=np.int64)
        except (OverflowError, ValueError):  # beyond int64, or digits int() refuses
            pass
    try:
        return np.array([float(c) if c != "" else np.nan for c in col], dtype=np.float64)
    except ValueError:
        return np.array(col, dtype=object)
