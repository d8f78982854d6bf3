"""The 2D weakly-compressible SPH water solver (compiled with numba).

Compiled functions are cached on disk.  Numba keys a cache entry on the source file of the function
itself, not on the files of the functions it calls, so an edited kernel could be served stale from
another module's cache.  The cache therefore lives in a folder named by a hash of this package's
sources (unless the user sets NUMBA_CACHE_DIR): any change to any kernel file starts a fresh cache.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path


def _configure_cache() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    import numba

    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "landsurge" / "numba"
    target = base / digest.hexdigest()[:16]
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError:
        return  # read-only home: numba falls back to its own locations
    numba.config.CACHE_DIR = str(target)


_configure_cache()
