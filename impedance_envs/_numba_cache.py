"""Where numba keeps the package's compiled kernels.

numba's ``cache=True`` keys each compiled function on the timestamp of its own source file only. A kernel in
one module that calls the physics in another (the env step in ``gripper/envs/kernel.py`` calling
``gripper/dynamics.py``) would keep stale machine code after the physics changes. So the whole cache lives in
a directory named by a hash of all of the package's sources: any edit anywhere starts a fresh cache.
The base directory is ``$NUMBA_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/impedance_envs/numba`` (default
``~/.cache``); it must be set before any kernel is compiled, hence in the package ``__init__``.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def source_hash() -> str:
    root = Path(__file__).resolve().parent
    h = hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def configure_numba_cache() -> str:
    import numba

    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "impedance_envs", "numba")
    path = os.path.join(base, source_hash())
    numba.config.CACHE_DIR = path
    return path
