"""numba's cache is keyed by the kernels' sources (studio.numba_cache): a changed callee in
another module starts a fresh directory instead of reusing stale compiled callers."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from studio import numba_cache
from studio.numba_cache import KERNEL_MODULES, kernel_digest

PACKAGE = Path(numba_cache.__file__).resolve().parent
DECORATOR = re.compile(r"^\s*@(?:numba\.)?njit\([^)]*cache\s*=\s*True", re.M)
"""A compiling decorator that caches (``@njit(cache=True, …)``), at the start of a line."""
VERSIONS = {"numba_version": "0.60.0", "python_version": "3.11.7"}


def _sources() -> dict[str, bytes]:
    return {p: (PACKAGE / p).read_bytes() for p in KERNEL_MODULES}


def test_every_module_that_caches_compiled_code_is_hashed() -> None:
    cached = sorted(str(f.relative_to(PACKAGE)) for f in PACKAGE.rglob("*.py")
                    if DECORATOR.search(f.read_text(encoding="utf-8")))
    assert cached, "the scan found no kernel module at all"
    assert cached == sorted(KERNEL_MODULES)


def test_the_digest_changes_with_any_kernel_source_and_with_the_compiler() -> None:
    sources = _sources()
    base = kernel_digest(sources, **VERSIONS)
    assert kernel_digest(dict(sources), **VERSIONS) == base  # pure
    for path in KERNEL_MODULES:  # the plant's kernels change: every caller's directory moves
        edited = dict(sources, **{path: sources[path] + b"\n# edited\n"})
        assert kernel_digest(edited, **VERSIONS) != base, path
    assert kernel_digest(sources, numba_version="0.61.0",
                         python_version="3.11.7") != base
    assert kernel_digest(sources, numba_version="0.60.0",
                         python_version="3.12.1") != base
    # path and content are not confused: moving bytes between two files changes it
    a, b = KERNEL_MODULES[:2]
    swapped = dict(sources, **{a: sources[b], b: sources[a]})
    assert kernel_digest(swapped, **VERSIONS) != base


def test_kernels_compile_into_the_directory_of_their_sources() -> None:
    from studio.dynamics import kernel as dk
    from studio.sitl import kernel as sk

    wanted = numba_cache.cache_dir()
    assert wanted.name == numba_cache.installed_digest()
    if os.environ.get("NUMBA_CACHE_DIR"):
        pytest.skip("NUMBA_CACHE_DIR is set: the user's directory is used as it is")
    callers = [v for v in vars(sk).values() if hasattr(v, "_cache")]  # (dispatchers)
    assert callers, "no compiled function found in studio.sitl.kernel"
    for fn in (dk.quat_to_matrix, *callers):
        path = Path(fn._cache._cache_path)  # (numba's cache locator for this function)
        assert wanted in path.parents, (fn, path)


def test_a_users_numba_cache_dir_is_used_as_it_is(tmp_path: Path) -> None:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "mine"))
    out = subprocess.run(
        [sys.executable, "-c", "from studio.dynamics import kernel as k; "
         "print(k.quat_to_matrix._cache._cache_path)"],
        env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert Path(out).parent == tmp_path / "mine"


def test_an_unwritable_cache_falls_back_to_the_temporary_directory(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    blocker = tmp_path / "not-a-directory"
    blocker.write_text("a file where the cache root would be")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(numba_cache, "_directory", None)  # (restored afterwards)
    got = Path(numba_cache.kernel_cache_dir())
    assert got.name == numba_cache.installed_digest()
    assert blocker not in got.parents and got.is_dir()


def test_kernel_modules_decorate_with_the_studios_njit() -> None:
    for path in KERNEL_MODULES:
        text = (PACKAGE / path).read_text(encoding="utf-8")
        assert "from studio.numba_cache import njit" in text, path
        assert "from numba import njit" not in text and "numba.njit(" not in text, path


def test_numba_code_outside_the_studio_keeps_its_own_cache(tmp_path: Path) -> None:
    """Importing every kernel leaves numba's setting as it was, so a user's own
    ``@njit(cache=True)`` does not compile into the studio's directory."""
    user = tmp_path / "users_kernel.py"
    user.write_text(
        "import numba\nfrom numba.core import config\nbefore = config.CACHE_DIR\n"
        "import studio.simulate, studio.sitl.kernel, studio.sweep.kernel\n"
        "assert config.CACHE_DIR == before, (before, config.CACHE_DIR)\n"
        "@numba.njit(cache=True)\ndef f(x):\n    return x + 1\n"
        "print(f._cache._cache_path)\n", encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run([sys.executable, str(user)], env=env, capture_output=True,
                         text=True, check=True, cwd=tmp_path).stdout.strip()
    assert out and Path(out).is_relative_to(tmp_path)  # numba's own place: beside the file
    assert numba_cache.CACHE_ROOT_NAME not in out
