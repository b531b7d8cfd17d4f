"""A disk cache for arrays that take seconds to compute and depend only on code and parameters.

The vehicle's two-slot contact lookup (:func:`.vehicle.contact_lookup`) takes 1–2 s of CPU to
build — one Newton solve of the wheelset roll per lateral position of the S1002/60E1 table —
and every ``fmea`` command that simulates builds it before its worker processes start. Kept
on disk, it loads in milliseconds.

An entry is named by the SHA-256 of everything its arrays are computed from: the caller's
parameters (their ``repr``), the source text of the modules that compute it, and the numpy
version; editing any of them makes a new entry, never a stale hit. Entries are ``.npz``
files in the package's ``__pycache__`` folder (where the compiled kernel's cache lies too)
or, when that is not writable, in ``$XDG_CACHE_HOME/fmea-steering`` (default
``~/.cache/fmea-steering``). They are written atomically (a temporary file renamed into
place), so concurrent processes never read half a file; an unreadable entry is recomputed
and replaced. Nothing is cached when neither folder is writable.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import zipfile
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

_HERE = Path(__file__).resolve().parent


def cache_dirs() -> list[Path]:
    """Where entries are looked for and written, in order."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return [_HERE / "__pycache__", Path(base) / "fmea-steering"]


def entry_key(name: str, params: str, sources: Iterable[Path]) -> str:
    """The hex digest naming an entry: ``name``, ``params``, the sources' bytes, numpy's version."""
    h = hashlib.sha256(f"{name}\0{params}\0numpy {np.__version__}".encode())
    for path in sources:
        h.update(b"\0" + Path(path).read_bytes())
    return h.hexdigest()


def _load(path: Path) -> dict[str, np.ndarray] | None:
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None


def _save(folder: Path, path: Path, arrays: dict[str, np.ndarray]) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=path.stem + ".", suffix=".tmp", dir=folder)
    except OSError:
        return False
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)  # type: ignore[arg-type]  # numpy's stub: a key could be its bool allow_pickle
        os.replace(tmp, path)
        return True
    except OSError:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        return False


def cached_arrays(
    name: str, params: str, sources: Iterable[Path], compute: Callable[[], dict[str, np.ndarray]]
) -> dict[str, np.ndarray]:
    """The arrays ``compute()`` returns for ``params``, from the cache when an entry for
    ``name``, ``params`` and ``sources`` exists, else computed and written to the first
    writable cache folder."""
    filename = _filename(name, params, sources)
    folders = cache_dirs()
    for folder in folders:
        path = folder / filename
        if path.is_file():
            arrays = _load(path)
            if arrays is not None:
                return arrays
    arrays = {k: np.asarray(v) for k, v in compute().items()}
    for folder in folders:
        if _save(folder, folder / filename, arrays):
            break
    return arrays


def is_cached(name: str, params: str, sources: Iterable[Path]) -> bool:
    """Whether an entry for ``name``, ``params`` and ``sources`` is on disk (it may still turn
    out unreadable, and then :func:`cached_arrays` computes it)."""
    filename = _filename(name, params, sources)
    return any((folder / filename).is_file() for folder in cache_dirs())


def _filename(name: str, params: str, sources: Iterable[Path]) -> str:
    return f"{name}-{entry_key(name, params, sources)[:24]}.npz"
