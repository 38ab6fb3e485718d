"""Streaming readers for LAMMPS text dumps (plain or gzip): per-atom ``dump custom`` and ``dump local``.

A frame is parsed whole from the decompressed byte stream: the header (9 lines) with plain Python, the
data block (N lines) in one C call (pandas' C parser when available, else ``numpy.fromstring``). Only one
frame plus one read chunk is held in memory at a time, so memory does not grow with trajectory length.

Errors never pass silently: a truncated gzip stream, a frame whose data block has the wrong number of
values, a malformed header, or missing columns raise :class:`DumpFormatError` naming the file, the frame
index within the file and (when it could be read) the timestep.

Formats (LAMMPS manual, ``dump``)::

    ITEM: TIMESTEP            ITEM: TIMESTEP
    <step>                    <step>
    ITEM: NUMBER OF ATOMS     ITEM: NUMBER OF ENTRIES
    <N>                       <N>
    ITEM: BOX BOUNDS pp ff pp ITEM: BOX BOUNDS pp ff pp
    xlo xhi [xy]              ...
    ylo yhi [xz]
    zlo zhi [yz]
    ITEM: ATOMS id type ...   ITEM: ENTRIES id1 id2 ...
    <N lines>                 <N lines>
"""
from __future__ import annotations

import gzip
import io
import re
import warnings
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

try:  # pandas' C tokenizer is ~2.5x faster than numpy.fromstring on dump text
    import pandas as _pd
except Exception:  # pragma: no cover - pandas comes with the snakemake plugin dependency
    _pd = None

from lammps_inputs.formats import ATOM_COLUMNS, CONTACT_COLUMNS  # noqa: F401,E402 (the columns the readers need)


_CHUNK = 1 << 22
_MARK = b"ITEM: TIMESTEP"


class DumpFormatError(ValueError):
    """A dump file that cannot be read as the expected LAMMPS format (names file and frame)."""


@dataclass
class DumpFrame:
    """One frame of a dump: ``data`` is an (n, ncol) float64 array with columns ``columns``."""

    timestep: int
    box: np.ndarray  # (3, 2) lower/upper bounds
    columns: tuple[str, ...]
    data: np.ndarray
    path: str
    index: int  # frame index within its file

    def col(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def cols(self, names: Sequence[str]) -> np.ndarray:
        idx = [self.columns.index(n) for n in names]
        return self.data[:, idx]


def numbered_files(folder: str | Path, pattern: str) -> list[Path]:
    """Files in ``folder`` matching glob ``pattern`` (e.g. ``atoms.*.gz``), sorted by the number in the name."""
    files = list(Path(folder).glob(pattern))

    def key(p: Path):
        nums = re.findall(r"\d+", p.name)
        return (int(nums[-1]) if nums else -1, p.name)

    return sorted(files, key=key)


def _open(path: Path):
    if path.suffix == ".gz":
        return gzip.open(path, "rb")
    return open(path, "rb")


def _parse_block(block: bytes, n: int, ncol: int, where: str) -> np.ndarray:
    if n == 0:
        return np.empty((0, ncol))
    arr = None
    if _pd is not None:
        try:
            arr = _pd.read_csv(
                io.BytesIO(block), sep=r"\s+", header=None, engine="c", dtype=np.float64
            ).to_numpy()
        except Exception as exc:  # unparsable text: report below with the numpy fallback's count
            raise DumpFormatError(f"{where}: corrupt data block ({type(exc).__name__}: {exc})") from None
        if arr.shape != (n, ncol) or not np.isfinite(arr).all():
            raise DumpFormatError(
                f"{where}: truncated or corrupt data block: expected {n} rows x {ncol} columns, "
                f"read {arr.shape[0]} x {arr.shape[1] if arr.ndim == 2 else '?'}"
                + ("" if arr.shape != (n, ncol) else " with missing/non-numeric values")
            )
        return arr
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        flat = np.fromstring(block, sep=" ")
    if flat.size != n * ncol:
        raise DumpFormatError(
            f"{where}: truncated or corrupt data block: expected {n} x {ncol} = {n * ncol} values, read {flat.size}"
        )
    return flat.reshape(n, ncol)


class _FrameSplitter:
    """The decompressed byte stream of one dump file cut into frames (each starting with 'ITEM: TIMESTEP').

    ``read1`` returns what could be decompressed so far, so a truncated stream still yields its complete frames
    and the error names the frame it cuts into (``pending_error``, raised where the cut is met)."""

    def __init__(self, fh):
        self.fh = fh
        self.buf = b""
        self.eof = False
        self.pending_error: str | None = None

    def fill(self) -> bool:
        if self.eof:
            return False
        try:
            chunk = self.fh.read1(_CHUNK) if hasattr(self.fh, "read1") else self.fh.read(_CHUNK)
        except (EOFError, OSError, zlib.error) as exc:
            self.pending_error = f"compressed stream is truncated or corrupt ({type(exc).__name__}: {exc})"
            self.eof = True
            return False
        if not chunk:
            self.eof = True
            return False
        self.buf += chunk
        return True

    def fail_if_pending(self, where: str) -> None:
        if self.pending_error is not None:
            raise DumpFormatError(f"{where}: {self.pending_error}")

    def next_frame(self, where: str) -> bytes | None:
        """The bytes of the next frame, None at the end of the file; ``where`` names the position in errors."""
        while len(self.buf) < 64 and self.fill():
            pass
        if not self.buf.strip():
            self.fail_if_pending(where)
            return None
        if self.buf.find(_MARK) != 0:
            raise DumpFormatError(f"{where}: expected 'ITEM: TIMESTEP', found {self.buf[:40]!r}")
        search_from = len(_MARK)
        while True:  # the end of this frame: the next frame marker or the end of the file
            end = self.buf.find(b"\n" + _MARK, search_from)
            if end >= 0:
                end += 1
                break
            search_from = max(len(_MARK), len(self.buf) - len(_MARK) - 1)
            if not self.fill():
                end = len(self.buf)
                self.fail_if_pending(where)
                break
        frame, self.buf = self.buf[:end], self.buf[end:]
        return frame


def _parse_header(lines: list[bytes], where: str, last_ts) -> tuple[int, int, np.ndarray, tuple[str, ...], str]:
    """(timestep, rows, box (3, 2), column names, where-with-timestep) of a frame's 9 header lines."""
    if len(lines) < 9:
        raise DumpFormatError(f"{where} (after timestep {last_ts}): truncated header")
    try:
        ts = int(lines[1])
        where += f" (timestep {ts})"
        if not lines[2].startswith(b"ITEM: NUMBER OF"):
            raise ValueError("no 'ITEM: NUMBER OF' line")
        n = int(lines[3])
        if not lines[4].startswith(b"ITEM: BOX BOUNDS"):
            raise ValueError("no 'ITEM: BOX BOUNDS' line")
        box = np.array([[float(v) for v in lines[5 + k].split()[:2]] for k in range(3)])
        head = lines[8].decode().split()
        if head[:2] not in (["ITEM:", "ATOMS"], ["ITEM:", "ENTRIES"]):
            raise ValueError(f"no 'ITEM: ATOMS/ENTRIES' line: {lines[8][:60]!r}")
    except (ValueError, IndexError, UnicodeDecodeError) as exc:
        raise DumpFormatError(f"{where}: malformed header ({exc})") from None
    return ts, n, box, tuple(head[2:]), where


def iter_dump(path: str | Path, required: Sequence[str] | None = None) -> Iterator[DumpFrame]:
    """Yield the frames of one LAMMPS text dump (``.gz`` or plain), streaming.

    ``required``: column names that must be present, in any order (else :class:`DumpFormatError` listing the
    missing ones); readers then take columns by name (:meth:`DumpFrame.col`).
    """
    path = Path(path)
    fh = _open(path)
    stream = _FrameSplitter(fh)
    index, last_ts = 0, None
    try:
        while True:
            frame = stream.next_frame(f"{path}: frame {index} (after timestep {last_ts})")
            if frame is None:
                return
            lines = frame.split(b"\n", 9)
            ts, n, box, columns, where = _parse_header(lines, f"{path}: frame {index}", last_ts)
            if required is not None:
                missing = [c for c in required if c not in columns]
                if missing:
                    raise DumpFormatError(
                        f"{where}: missing columns {missing} (has {list(columns)}; needs {list(required)})")
            block = lines[9] if len(lines) > 9 else b""
            yield DumpFrame(ts, box, columns, _parse_block(block, n, len(columns), where), str(path), index)
            last_ts = ts
            index += 1
    finally:
        fh.close()


def iter_dumps(paths: Sequence[str | Path], required: Sequence[str] | None = None) -> Iterator[DumpFrame]:
    """Frames of several dump files in order (e.g. ``numbered_files(RUN_DIR/'dump', 'atoms.*.gz')``)."""
    for p in paths:
        yield from iter_dump(p, required)


def count_frames(paths: Sequence[str | Path]) -> int:
    """Number of frames (counts 'ITEM: TIMESTEP' markers; decompresses but does not parse)."""
    n = 0
    for p in paths:
        with _open(Path(p)) as fh:
            tail = b""
            while True:
                try:
                    chunk = fh.read(_CHUNK)
                except (EOFError, OSError, zlib.error) as exc:
                    raise DumpFormatError(f"{p}: compressed stream is truncated or corrupt ({exc})") from None
                if not chunk:
                    break
                s = tail + chunk
                n += s.count(_MARK) - tail.count(_MARK)
                tail = s[-len(_MARK):]
    return n


def read_raw(paths: Sequence[str | Path]) -> tuple[int, int]:
    """Decompress and parse every frame, nothing else (the I/O limit); returns (frames, rows)."""
    nf = nr = 0
    for fr in iter_dumps(paths):
        nf += 1
        nr += fr.data.shape[0]
    return nf, nr


def write_dump(fh, timestep: int, box, columns: Sequence[str], data: np.ndarray, local: bool = False,
               boundary: str = "pp ff pp", fmt: str | Sequence[str] = "%.10g") -> None:
    """Write one frame in LAMMPS text dump format (used for synthetic test data and tools).

    ``fh`` is a binary file object (plain or ``gzip.open(..., 'wb')``); ``local=True`` writes a ``dump local``
    frame (``NUMBER OF ENTRIES`` / ``ENTRIES``).
    """
    box = np.asarray(box, dtype=float)
    what = ("ENTRIES", "ENTRIES") if local else ("ATOMS", "ATOMS")
    head = (
        f"ITEM: TIMESTEP\n{int(timestep)}\nITEM: NUMBER OF {what[0]}\n{len(data)}\n"
        f"ITEM: BOX BOUNDS {boundary}\n"
        + "".join(f"{lo:.16e} {hi:.16e}\n" for lo, hi in box)
        + f"ITEM: {what[1]} {' '.join(columns)}\n"
    )
    fh.write(head.encode())
    if len(data):
        s = io.StringIO()
        np.savetxt(s, np.asarray(data), fmt=fmt)
        fh.write(s.getvalue().encode())
