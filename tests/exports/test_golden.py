"""Exported bytes equal the committed goldens (regenerate: python tests/golden/regen.py)."""

from __future__ import annotations

import difflib

import pytest

from tests.golden.regen import GOLDEN_DIR, GOLDEN_PRESETS, golden_files


@pytest.mark.parametrize("preset", GOLDEN_PRESETS)
def test_exports_match_the_golden_files(preset: str) -> None:
    folder = GOLDEN_DIR / preset
    expected = {str(p.relative_to(folder)): p.read_bytes()
                for p in sorted(folder.rglob("*")) if p.is_file()}
    actual = golden_files(preset)
    assert sorted(actual) == sorted(expected), "the set of exported files changed"
    for rel, data in actual.items():
        if data != expected[rel]:
            diff = "".join(difflib.unified_diff(
                expected[rel].decode().splitlines(keepends=True),
                data.decode().splitlines(keepends=True), f"golden/{rel}", f"export/{rel}"))
            pytest.fail(f"{preset}: {rel} differs from its golden file:\n{diff[:3000]}")


def test_goldens_hold_the_expected_variants() -> None:
    proto = {str(p.relative_to(GOLDEN_DIR / "prototype")) for p in
             (GOLDEN_DIR / "prototype").rglob("*") if p.is_file()}
    hexa = {str(p.relative_to(GOLDEN_DIR / "hexa-x")) for p in
            (GOLDEN_DIR / "hexa-x").rglob("*") if p.is_file()}
    assert "apm/6dof/frame_6dof.lua" in proto and "apm/standard/frame_standard.parm" not in proto
    assert "apm/6dof/frame_6dof.lua" not in hexa and "apm/standard/frame_standard.parm" in hexa
