"""Files written atomically, and file checksums.

A file is written to a temporary file in its own folder and renamed onto its name
(``os.replace``, atomic on one file system), so a run killed at any point leaves the whole
old file or the whole new one, never half of either. The default temporary name,
``.<name>.<pid>.tmp``, is hidden and differs per process, so parallel writers never share one.
"""
from __future__ import annotations

import hashlib
import os
from contextlib import contextmanager
from pathlib import Path


def tmp_path(path: str | Path, suffix: str = "") -> Path:
    """The default temporary file of ``path``: ``.<name>.<pid>.tmp<suffix>`` beside it (``suffix``
    for writers that insist on an extension, e.g. ``np.savez``'s ``.npz``)."""
    path = Path(path)
    return path.with_name(f".{path.name}.{os.getpid()}.tmp{suffix}")


@contextmanager
def atomic_path(path: str | Path, tmp: str | Path | None = None, suffix: str = ""):
    """Yield a temporary path to write ``path``'s new contents to (with any writer: pyarrow,
    ``torch.save``, ``np.savez``); on leaving the block without an error it is renamed onto
    ``path``. ``tmp``: that temporary path (default :func:`tmp_path` with ``suffix``); give it
    where the writer records its file's name in the bytes (``torch.save`` does)."""
    path = Path(path)
    tmp = Path(tmp) if tmp is not None else tmp_path(path, suffix)
    yield tmp
    os.replace(tmp, path)


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path``."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def atomic_write_text(path: str | Path, text: str, encoding: str | None = None) -> Path:
    """Write ``text`` to ``path`` atomically (``Path.write_text``'s encoding); returns ``path``."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding=encoding)
    return Path(path)


def file_sha256(path: str | Path) -> str:
    """The sha256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def is_note(rel: Path) -> bool:
    """Hidden files and Markdown notes (``README``, ``CHANGELOG``): documentation, not inputs."""
    return any(part.startswith(".") for part in rel.parts) or rel.suffix == ".md"


def tree_sha256(folder: str | Path, exclude=is_note) -> str:
    """The sha256 of every file under ``folder``: their paths relative to it and their bytes, in
    sorted order, leaving out the files for which ``exclude(relative path)`` is true (by default
    :func:`is_note`)."""
    folder = Path(folder)
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder)
        if not p.is_file() or exclude(rel):
            continue
        h.update(str(rel.as_posix()).encode() + b"\0" + file_sha256(p).encode() + b"\0")
    return h.hexdigest()


__all__ = ["tmp_path", "atomic_path", "atomic_write_bytes", "atomic_write_text", "file_sha256", "is_note",
           "tree_sha256"]
