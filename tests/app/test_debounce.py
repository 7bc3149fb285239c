"""The session's debouncer (studio.app.debounce): the newest call per key runs once its
delay has passed, on one long-lived thread — no thread per call."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

import pytest

from studio.app.debounce import Debouncer


def wait_for(check: Callable[[], bool], timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return True
        time.sleep(0.01)
    return check()


@pytest.fixture
def debouncer() -> Iterator[Debouncer]:
    d = Debouncer()
    yield d
    d.close()


def test_the_newest_call_of_a_key_runs_once_after_its_delay(debouncer: Debouncer) -> None:
    ran: list[tuple[str, str]] = []
    for value in ("a", "b", "c"):  # a drag: each call replaces the one before
        debouncer.call("k", lambda v=value: ran.append((v, threading.current_thread().name)),
                       delay_s=0.2)
    assert ran == [] and debouncer.pending() == ["k"]  # not before its delay
    assert wait_for(lambda: ran != [])
    time.sleep(0.3)
    assert ran == [("c", "studio-debounce")]
    assert debouncer.pending() == []


def test_keys_are_independent_and_run_in_due_order(debouncer: Debouncer) -> None:
    ran: list[str] = []
    debouncer.call("slow", lambda: ran.append("slow"), delay_s=0.4)
    debouncer.call("fast", lambda: ran.append("fast"), delay_s=0.05)
    assert wait_for(lambda: len(ran) == 2)
    assert ran == ["fast", "slow"]


def test_calls_start_no_thread_each(debouncer: Debouncer) -> None:
    before = threading.active_count()
    done = threading.Event()
    for i in range(200):
        debouncer.call(f"k{i % 3}", done.set, delay_s=0.05)
    assert threading.active_count() <= before + 1  # the one worker
    assert done.wait(10)


def test_a_failing_call_does_not_stop_the_others(debouncer: Debouncer,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    ran: list[str] = []

    def fail() -> None:
        raise RuntimeError("boom")

    debouncer.call("bad", fail, delay_s=0.0)
    debouncer.call("good", lambda: ran.append("good"), delay_s=0.1)
    assert wait_for(lambda: ran == ["good"])
    assert "RuntimeError: boom" in capsys.readouterr().err


def test_close_drops_pending_calls_and_ignores_new_ones() -> None:
    d = Debouncer()
    ran: list[str] = []
    d.call("k", lambda: ran.append("late"), delay_s=0.2)
    d.close()
    d.call("k", lambda: ran.append("after close"), delay_s=0.0)
    time.sleep(0.4)
    assert ran == [] and d.pending() == []


def test_a_call_made_while_another_runs_waits_for_its_turn(debouncer: Debouncer) -> None:
    release = threading.Event()
    ran: list[str] = []
    debouncer.call("long", lambda: (release.wait(5), ran.append("long")), delay_s=0.0)
    assert wait_for(lambda: debouncer.pending() == [])  # the long call is running
    debouncer.call("next", lambda: ran.append("next"), delay_s=0.0)
    time.sleep(0.1)
    assert ran == []
    release.set()
    assert wait_for(lambda: ran == ["long", "next"])


def test_a_sooner_call_wakes_the_worker_sleeping_on_a_later_one(debouncer: Debouncer) -> None:
    ran: list[str] = []
    debouncer.call("later", lambda: ran.append("later"), delay_s=30.0)
    time.sleep(0.1)  # the worker now sleeps until "later" is due
    debouncer.call("sooner", lambda: ran.append("sooner"), delay_s=0.05)
    assert wait_for(lambda: ran == ["sooner"], timeout=5.0)
    assert debouncer.pending() == ["later"]


def test_a_replaced_call_runs_at_its_new_time_not_the_old_one(debouncer: Debouncer) -> None:
    ran: list[float] = []
    t0 = time.monotonic()
    debouncer.call("k", lambda: ran.append(-1.0), delay_s=0.1)
    time.sleep(0.05)  # the worker sleeps until the first call's time
    debouncer.call("k", lambda: ran.append(time.monotonic() - t0), delay_s=0.4)
    time.sleep(0.2)  # past the first call's time: it was replaced, nothing ran
    assert ran == []
    assert wait_for(lambda: len(ran) == 1)
    assert ran[0] >= 0.4
