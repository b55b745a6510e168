"""Atomic file output: nothing the user has is ever left half-written.

Every output file is written to a temporary file in the same folder and moved into place with
:func:`os.replace`, which is atomic on POSIX. A crash or Ctrl-C leaves either the old file or
the new one, never a truncated mix.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Iterator


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success move it onto ``path``.

    On any exception (including KeyboardInterrupt) the temporary file is removed and ``path``
    is untouched.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp creates the file private (0600); give it the permissions any new file of the
        # user's would have (0666 less the umask).
        os.chmod(tmp_path, 0o666 & ~_current_umask())
        os.replace(tmp_path, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_netcdf_atomic(dataset, path: str | os.PathLike, **kwargs) -> None:
    """Write an xarray Dataset to netCDF atomically."""
    with atomic_path(path) as tmp:
        dataset.to_netcdf(tmp, **kwargs)


def user_cache_dir() -> Path:
    """wectune's cache folder: ``$WECTUNE_CACHE_DIR``, else ``$XDG_CACHE_HOME/wectune``, else
    ``~/.cache/wectune``. Everything in it can be deleted at any time."""
    env = os.environ.get("WECTUNE_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "wectune"


def cached_arrays(kind: str, key_parts, compute) -> dict:
    """Arrays kept in :func:`user_cache_dir` under ``kind/``, computed on a miss.

    For results that are costly to compute and a pure function of their inputs (a radiation
    fit, a discretisation). The entry is a ``.npz`` read with ``allow_pickle=False`` (data,
    never code), keyed by the sha256 of ``key_parts`` (bytes or text: every input and the
    source of the computation) and of the numpy and scipy versions. A missing, unreadable or
    incomplete entry is computed again; one that cannot be written only costs the computation
    next time.

    Parameters
    ----------
    kind : str
        Sub-folder of the cache.
    key_parts : iterable of bytes or str
    compute : callable
        ``compute() -> dict`` of name -> array (or scalar) on a miss.

    Returns
    -------
    dict
        name -> ndarray, the same values whether computed or read.
    """
    import hashlib
    import io as _io
    from importlib import metadata

    import numpy as np

    h = hashlib.sha256()
    for part in key_parts:
        h.update(part if isinstance(part, bytes) else str(part).encode())
        h.update(b"\0")
    for package in ("numpy", "scipy"):
        try:
            h.update(f"{package}={metadata.version(package)}".encode())
        except metadata.PackageNotFoundError:
            pass
    path = user_cache_dir() / kind / f"{h.hexdigest()}.npz"
    try:
        with np.load(path, allow_pickle=False) as f:
            return {name: f[name] for name in f.files}
    except (OSError, KeyError, ValueError):
        pass
    arrays = {name: np.asarray(value) for name, value in compute().items()}
    buf = _io.BytesIO()
    np.savez(buf, **arrays)
    try:
        write_bytes_atomic(path, buf.getvalue())
    except OSError:
        pass
    return arrays
