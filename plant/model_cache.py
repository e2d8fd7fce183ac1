"""Disk cache of discretised state-space matrices, so that a run needs no python-control.

Importing python-control (which pulls in SciPy's signal, stats and interpolate packages and
matplotlib) takes seconds, several times the wire libraries; a discretisation itself takes
milliseconds. Each result is stored once, losslessly (its four float64 matrices in an
``.npz``), under :func:`cache_dir`, named by a hash of everything it depends on: the
continuous model's arrays (shape and bytes), the recipe (method, step, ...) and the versions
of numpy, python-control and SciPy (a new SciPy may round its ``expm`` differently, and a run
must not depend on which version filled the cache). The cache only ever saves time: an entry
that cannot be read or does not hold a consistent state space is computed again and
replaced, and a directory that cannot be written means no caching, with a warning.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.metadata
import os
import tempfile
import warnings
import zipfile
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
StateSpaceMatrices = tuple[FloatArray, FloatArray, FloatArray, FloatArray]

_FORMAT = "hilbench-discretisation-1"
"""Part of every key: a change of what an entry holds changes it."""
_NAMES = ("a", "b", "c", "d")
_UNREADABLE = (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error)


def cache_dir() -> Path:
    """``$HILBENCH_CACHE_DIR``, else ``$XDG_CACHE_HOME/hilbench``, else ``~/.cache/hilbench``.

    A relative ``XDG_CACHE_HOME`` is ignored, as the XDG base-directory specification says.
    """
    explicit = os.environ.get("HILBENCH_CACHE_DIR")
    if explicit:
        return Path(explicit)
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if os.path.isabs(xdg) else Path.home() / ".cache"
    return base / "hilbench"


def cache_key(recipe: str, continuous: Sequence[FloatArray]) -> str:
    """The hex digest naming the entry of ``recipe`` applied to the ``continuous`` arrays."""
    digest = hashlib.sha256()
    versions = (f"{name}={_version(name)}" for name in ("control", "scipy"))
    digest.update("\n".join((_FORMAT, recipe, f"numpy={np.__version__}", *versions)).encode())
    for array in continuous:
        plain = np.ascontiguousarray(array, dtype=np.float64)
        digest.update(f"\n{plain.shape}\n".encode())
        digest.update(plain.tobytes())
    return digest.hexdigest()


def cached_state_space(
    recipe: str,
    continuous: Sequence[FloatArray],
    compute: Callable[[], Sequence[FloatArray]],
) -> StateSpaceMatrices:
    """The discrete ``(A, B, C, D)`` of ``recipe`` on ``continuous``: from the cache, or else
    from ``compute()`` (stored for next time).

    ``recipe`` names the discretisation and every parameter it takes (floats by ``repr``,
    which is exact), e.g. ``"zoh dt=0.001"``; ``continuous`` holds the arrays of the model.
    """
    try:
        path = cache_dir() / f"{cache_key(recipe, continuous)}.npz"
    except RuntimeError:  # no home directory to keep a cache in
        return _as_matrices(compute())
    try:
        return _entry(path)
    except _MissingEntryError:
        pass
    matrices = _as_matrices(compute())
    try:
        _store(path, matrices)
    except OSError as error:
        warnings.warn(
            f"hilbench: cannot write the model cache in {path.parent} ({error.strerror}); "
            "models are discretised again (python-control imported) on every run",
            RuntimeWarning,
            stacklevel=1,  # one location and one text per directory: shown once
        )
    return matrices


@functools.cache  # what is installed does not change under a running process
def _version(distribution: str) -> str:
    """The installed version of ``distribution``, read without importing it.

    From the ``Version`` header of its metadata: ``importlib.metadata.version`` parses the
    whole file, 6 ms for SciPy's 60 kB (a licence text); found once per process (a real-time
    run builds its rig twice, warm-up and run, with four cached models each).
    """
    try:
        found = importlib.metadata.distribution(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "none"
    text = found.read_text("METADATA") or found.read_text("PKG-INFO") or ""
    headers = text.split("\n\n", 1)[0]
    for line in headers.splitlines():
        name, _, value = line.partition(":")
        if name == "Version":
            return value.strip()
    return found.version


def _as_matrices(arrays: Sequence[FloatArray]) -> StateSpaceMatrices:
    a, b, c, d = (np.asarray(array, dtype=np.float64) for array in arrays)
    return a, b, c, d


class _MissingEntryError(Exception):
    """No usable entry at a path (so that :func:`_entry` remembers only what it found)."""


@functools.lru_cache(maxsize=256)
def _entry(path: Path) -> StateSpaceMatrices:
    """The entry at ``path``, read once per process (a real-time run builds its rig twice,
    warm-up and run); its arrays are read-only, as they are shared. An entry is named by
    the hash of all it holds, so what was read stays true."""
    found = _load(path)
    if found is None:
        raise _MissingEntryError(path)
    for matrix in found:
        matrix.flags.writeable = False
    return found


def _load(path: Path) -> StateSpaceMatrices | None:
    """The entry at ``path``; None when missing, unreadable or not a consistent state space."""
    try:
        loaded = np.load(path, allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):
            return None
        with loaded:
            if sorted(loaded.files) != sorted(_NAMES):
                return None
            a, b, c, d = (loaded[name] for name in _NAMES)
    except _UNREADABLE:
        return None
    if not all(m.dtype == np.float64 and m.ndim == 2 for m in (a, b, c, d)):
        return None
    (n, n_a), (n_b, m), (p, n_c), (p_d, m_d) = a.shape, b.shape, c.shape, d.shape
    if not (n == n_a == n_b == n_c and p == p_d and m == m_d):
        return None
    return a, b, c, d


def _store(path: Path, matrices: StateSpaceMatrices) -> None:
    """Write the entry atomically: a temporary file in the same directory, then a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as file:
            a, b, c, d = matrices
            np.savez(file, a=a, b=b, c=c, d=d)
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise
