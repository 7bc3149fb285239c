"""kaleido's browser driver (choreographer) logs a garbled message on Chromium's pipe as a
traceback on stderr and drops it; ``studio figures`` keeps such logs off the user's stderr
while images render (a render that fails still raises FigureError with one sentence), and
the loggers are as they were afterwards.

kaleido is replaced by a stand-in that logs the way choreographer does — through the
logger that exists at import time and through one created during the render — because the
garbled message itself cannot be provoked on demand (seen once in 3,878 fuzz cases)."""

from __future__ import annotations

import logging
import sys
import types
from typing import Any

import pytest

from studio.figures.render import BROWSER_LOGGERS, FigureError, figure_images


class _Figure:
    def to_dict(self) -> dict[str, Any]:
        return {"data": [], "layout": {}}


def _fake_kaleido(*, fail: bool) -> types.ModuleType:
    class Kaleido:
        def __init__(self, **_kw: Any) -> None:
            pass

        async def __aenter__(self) -> Kaleido:
            return self

        async def __aexit__(self, *_exc: object) -> None:
            return None

        async def calc_fig(self, _fig: dict[str, Any], opts: dict[str, Any]) -> bytes:
            try:
                raise ValueError("Expecting value: line 1 column 1 (char 0)")
            except ValueError:
                logging.getLogger("choreographer.channels.pipe").exception(
                    "JSONError decoding message. Ignoring")
            logging.getLogger("choreographer.browsers.late_child").error("late logger")
            logging.getLogger("kaleido").warning("kaleido says something")
            if fail:
                raise RuntimeError("browser went away. details")
            return b"\x89PNG" + opts["format"].encode()

    module = types.ModuleType("kaleido")
    module.Kaleido = Kaleido  # type: ignore[attr-defined]
    return module


def _ours(record: logging.LogRecord) -> bool:
    return record.name.split(".")[0] in BROWSER_LOGGERS


@pytest.mark.parametrize("fail", [False, True])
def test_browser_driver_logs_stay_off_stderr(monkeypatch: pytest.MonkeyPatch,
                                             caplog: pytest.LogCaptureFixture,
                                             fail: bool) -> None:
    """Every record that reaches the root logger's handlers would reach the user's stderr
    (there, Python's last-resort handler prints WARNING and above): none may during the
    render, and the loggers work as before afterwards."""
    caplog.set_level(logging.DEBUG)
    logging.getLogger("choreographer.channels.pipe")  # exists before, like after import
    before = {name: (logging.getLogger(name).level, logging.getLogger(name).disabled)
              for name in (*BROWSER_LOGGERS, "choreographer.channels.pipe")}
    monkeypatch.setitem(sys.modules, "kaleido", _fake_kaleido(fail=fail))
    if fail:
        with pytest.raises(FigureError, match="browser went away"):
            figure_images([("a", _Figure())], "png")
    else:
        assert figure_images([("a", _Figure())], "png") == {"a": b"\x89PNGpng"}
    assert [r.getMessage() for r in caplog.records if _ours(r)] == []
    after = {name: (logging.getLogger(name).level, logging.getLogger(name).disabled)
             for name in before}
    assert after == before
    logging.getLogger("choreographer.channels.pipe").error("after the render: shown again")
    logging.getLogger("choreographer.browsers.late_child").error("and this one")
    assert [r.getMessage() for r in caplog.records if _ours(r)] == [
        "after the render: shown again", "and this one"]
