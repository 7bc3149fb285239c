"""Where numba keeps the studio's compiled kernels: one directory per version of their sources.

numba's own cache (``@njit(cache=True)``) checks a compiled function against the modification
time of the file that holds it, and nothing else. A kernel that calls a function of another
module — the SITL frame (:mod:`studio.sitl.kernel`) and the simulation loop
(:mod:`studio.simulate`) call the plant's kernels in :mod:`studio.dynamics.kernel` — keeps its
compiled code when only that other module changes, so an edited or upgraded studio could go on
flying the old plant. The studio's kernels therefore compile into a directory named by a hash
of every kernel module's source (:data:`KERNEL_MODULES`), of numba's version and of Python's:
any change to any of them starts a fresh directory, and an unchanged checkout reuses what it
compiled before.

Kernel modules decorate with this module's :func:`njit` instead of ``numba.njit``: it sets the
directory for the decoration only, so numba code outside the studio keeps its own cache.
Setting ``NUMBA_CACHE_DIR`` (numba's documented setting) chooses the place yourself; it is
then used as it is, without the hash.
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
import threading
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numba
from numba.core import config

KERNEL_MODULES: tuple[str, ...] = (
    "control/kernel.py",
    "dynamics/kernel.py",
    "simulate.py",
    "sitl/kernel.py",
    "sweep/kernel.py",
)
"""Every module of the package (path under ``studio/``) that compiles with ``cache=True``
(``tests/test_numba_cache.py`` checks that none is missing). A compiled function may call and
read only what these modules define: numba freezes the globals it reads into the compiled
code, so a constant from any other module would not move the directory when it changes."""

CACHE_ROOT_NAME = "multirotor-studio"
"""Directory under the user's cache directory (``$XDG_CACHE_HOME``, else ``~/.cache``)."""

DIGEST_CHARS = 16
"""Hex characters of the source hash in the directory's name."""

_PACKAGE = Path(__file__).resolve().parent


def kernel_digest(sources: Mapping[str, bytes], *, numba_version: str,
                  python_version: str) -> str:
    """Hex hash of the kernel modules' ``sources`` (path → bytes) and the versions compiled
    with (pure: the same inputs always give the same name)."""
    h = hashlib.sha256()
    for path in sorted(sources):
        h.update(path.encode() + b"\0" + sources[path] + b"\0")
    h.update(f"numba {numba_version}; python {python_version}".encode())
    return h.hexdigest()[:DIGEST_CHARS]


def installed_digest() -> str:
    """:func:`kernel_digest` of the kernel modules installed with this package."""
    sources = {path: (_PACKAGE / path).read_bytes() for path in KERNEL_MODULES}
    return kernel_digest(sources, numba_version=numba.__version__,
                         python_version=".".join(map(str, sys.version_info[:3])))


def cache_root() -> Path:
    """The user's cache directory for the studio (``$XDG_CACHE_HOME`` or ``~/.cache``)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / CACHE_ROOT_NAME


def cache_dir() -> Path:
    """The directory the kernels of this installation compile into."""
    return cache_root() / "numba" / installed_digest()


_directory: str | None = None
_lock = threading.Lock()


def kernel_cache_dir() -> str:
    """The directory the studio's kernels compile into, created on first use:
    ``NUMBA_CACHE_DIR`` when set, else :func:`cache_dir` — or, when the user's cache cannot be
    written, the same name under the system's temporary directory."""
    global _directory
    with _lock:
        if _directory is None:
            mine = os.environ.get("NUMBA_CACHE_DIR")
            if mine:
                _directory = mine
            else:
                wanted = cache_dir()
                try:
                    wanted.mkdir(parents=True, exist_ok=True)
                except OSError:
                    wanted = (Path(tempfile.gettempdir()) / CACHE_ROOT_NAME / "numba"
                              / wanted.name)
                    wanted.mkdir(parents=True, exist_ok=True)
                _directory = str(wanted)
        return _directory


def njit(*args: Any, **options: Any) -> Any:
    """``numba.njit`` whose cache (``cache=True``) lives in :func:`kernel_cache_dir`.

    numba picks a compiled function's cache directory when it is decorated (from
    ``numba.core.config.CACHE_DIR``), so the directory is set for the decoration only and
    put back at once: numba code outside the studio keeps its own cache."""
    if len(args) == 1 and callable(args[0]) and not options:  # bare @njit
        return _decorated(numba.njit, args[0])
    return lambda fn: _decorated(numba.njit(*args, **options), fn)


def _decorated(decorator: Callable[[Any], Any], fn: Any) -> Any:
    directory = kernel_cache_dir()
    with _lock:
        before = config.CACHE_DIR
        config.CACHE_DIR = directory
        try:
            return decorator(fn)
        finally:
            config.CACHE_DIR = before
