"""Atomic output keeps the user's ordinary permissions and leaves nothing behind."""

from __future__ import annotations

import os
import stat

import pytest

from studio.files import make_staging_dir, write_atomic


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_written_files_and_folders_follow_the_umask(tmp_path) -> None:
    old = os.umask(0o022)
    try:
        f = write_atomic(tmp_path / "a" / "design.toml", "x = 1\n")
        d = make_staging_dir(tmp_path, "bundle", ".tmp")
    finally:
        os.umask(old)
    assert f.read_text() == "x = 1\n"
    assert _mode(f) == 0o644 and _mode(d) == 0o755
    assert sorted(p.name for p in f.parent.iterdir()) == ["design.toml"]


def test_a_failed_write_leaves_no_temporary_file(tmp_path) -> None:
    with pytest.raises(TypeError):
        write_atomic(tmp_path / "out.csv", 42)  # type: ignore[arg-type]
    assert list(tmp_path.iterdir()) == []
