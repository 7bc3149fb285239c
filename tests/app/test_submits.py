"""A form's submit callback is a coroutine that returns after the redraw it causes
(:mod:`studio.app.submits`): the commit runs off the event loop, the wait is bounded, and
a failing commit is shown like any widget error."""

from __future__ import annotations

import asyncio
import inspect
import threading
import time
from typing import Any

from studio.app.submits import SUBMIT_WAIT_S, after_redraw


class FakeState:
    def __init__(self, shown_after_s: float) -> None:
        self.shown_after_s = shown_after_s
        self.waits: list[float] = []

    def wait_shown(self, seq: int | None = None, timeout: float = 10.0) -> bool:
        """Like DesignState.wait_shown: the redraw is on screen after ``shown_after_s``."""
        self.waits.append(timeout)
        time.sleep(min(self.shown_after_s, timeout))
        return self.shown_after_s <= timeout


class FakeSession:
    def __init__(self, shown_after_s: float = 0.0) -> None:
        self.state = FakeState(shown_after_s)
        self.errors: list[BaseException] = []

    def guarded(self, fn: Any) -> Any:
        def wrapper(*args: Any) -> Any:
            try:
                return fn(*args)
            except Exception as exc:
                self.errors.append(exc)
                return None
        return wrapper


def run(coro: Any) -> float:
    t0 = time.perf_counter()
    asyncio.run(coro)
    return time.perf_counter() - t0


def test_the_callback_is_a_coroutine_viser_awaits() -> None:
    # viser awaits coroutine submit callbacks before it sends the form's echo; a plain
    # function would be handed to its thread pool and the echo sent at once.
    submit = after_redraw(FakeSession(), lambda _e: None)
    assert inspect.iscoroutinefunction(submit)


def test_commit_runs_off_the_event_loop_then_waits_for_the_redraw() -> None:
    session = FakeSession()
    seen: list[tuple[str, Any]] = []
    loop_thread: list[int] = []

    def commit(event: Any) -> None:
        seen.append(("commit", event))
        assert threading.get_ident() != loop_thread[0]

    async def main() -> None:
        loop_thread.append(threading.get_ident())
        await after_redraw(session, commit)("enter")

    run(main())
    assert seen == [("commit", "enter")]
    assert session.state.waits == [SUBMIT_WAIT_S]


def test_the_wait_is_bounded() -> None:
    session = FakeSession(shown_after_s=30.0)  # a redraw that never comes in time
    took = run(after_redraw(session, lambda _e: None, wait_s=0.2)(None))
    assert session.state.waits == [0.2]
    assert 0.15 <= took < 5.0


def test_the_event_loop_keeps_running_during_the_wait() -> None:
    session = FakeSession(shown_after_s=0.3)
    ticks: list[float] = []

    async def ticker() -> None:
        for _ in range(5):
            ticks.append(time.perf_counter())
            await asyncio.sleep(0.03)

    async def main() -> None:
        await asyncio.gather(after_redraw(session, lambda _e: None)(None), ticker())

    run(main())
    assert len(ticks) == 5 and ticks[-1] - ticks[0] < 0.3  # not held up by the wait


def test_a_failing_commit_is_guarded_and_still_lets_the_echo_go() -> None:
    session = FakeSession()

    def commit(_event: Any) -> None:
        raise ValueError("bad text")

    run(after_redraw(session, commit)(None))
    assert [str(e) for e in session.errors] == ["bad text"]
    assert session.state.waits == [SUBMIT_WAIT_S]
