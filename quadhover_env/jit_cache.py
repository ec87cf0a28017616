"""Keep numba's on-disk cache from serving stale code: key it on every source the kernels inline.

numba (0.68) keys a cached function on its own file's modification time only, so a compiled kernel
that inlines :mod:`~quadhover_env.dynamics`, :mod:`~quadhover_env.reward` or
:mod:`~quadhover_env.spaces` keeps running the old equations after one of those files is edited.
Before anything is compiled, :func:`invalidate_stale_caches` hashes every ``.py`` file of the
packages that hold compiled code (``quadhover_env`` and ``baselines``, whose fuzzy policy compiles
the dynamics too) and, if the digest differs from the one stamped beside the cache, deletes that
package's cached ``*.nbi`` / ``*.nbc`` files, so numba recompiles from the current sources. It runs
when ``quadhover_env`` is imported (``baselines`` imports it first). Honours ``NUMBA_CACHE_DIR``.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["source_digest", "cache_dirs", "invalidate_stale_caches"]

STAMP = "quadhover_sources.sha256"
"""Name of the stamp file, written in each cache directory."""

UNCOMPILED = frozenset({"render"})
"""Subpackages with no compiled code (the renderer): editing them does not invalidate the kernels."""


def source_digest(roots) -> str:
    """SHA-256 over the relative paths and bytes of every ``.py`` file under ``roots`` (sorted)."""
    h = hashlib.sha256()
    for root in roots:
        root = Path(root)
        for path in sorted(root.rglob("*.py")):
            if "__pycache__" in path.parts or UNCOMPILED.intersection(path.relative_to(root).parts[:-1]):
                continue
            h.update(str(path.relative_to(root.parent)).encode())
            h.update(b"\0")
            h.update(path.read_bytes())
            h.update(b"\0")
    return h.hexdigest()


def cache_dirs(root: Path) -> list[Path]:
    """numba's cache directories for the sources under ``root``: each ``__pycache__`` beside them,
    or their mirror under ``NUMBA_CACHE_DIR`` when that is set."""
    base = os.environ.get("NUMBA_CACHE_DIR")
    dirs = []
    for folder in sorted({p.parent for p in Path(root).rglob("*.py") if "__pycache__" not in p.parts}):
        if base:
            dirs.append(Path(base) / Path(os.path.abspath(folder)).relative_to(Path(os.path.abspath(folder)).anchor))
        else:
            dirs.append(folder / "__pycache__")
    return dirs


def invalidate_stale_caches(roots, digest: str | None = None) -> int:
    """Delete cached numba files under ``roots`` built from other sources; returns how many went.

    Never raises for a read-only or racing install (another process may be doing the same).
    """
    digest = digest or source_digest(roots)
    removed = 0
    for root in roots:
        for folder in cache_dirs(root):
            stamp = folder / STAMP
            try:
                if stamp.is_file() and stamp.read_text().strip() == digest:
                    continue
                if not folder.is_dir():
                    continue
                for f in list(folder.glob("*.nbi")) + list(folder.glob("*.nbc")):
                    try:
                        f.unlink()
                        removed += 1
                    except FileNotFoundError:
                        pass
                stamp.write_text(digest + "\n")
            except OSError:
                pass
    return removed


def package_roots() -> list[Path]:
    """``quadhover_env`` and, if it sits beside it, ``baselines``."""
    here = Path(__file__).resolve().parent
    roots = [here]
    baselines = here.parent / "baselines"
    if (baselines / "__init__.py").is_file():
        roots.append(baselines)
    return roots
