"""The editor's owner thread: order, inline calls, jobs that always report, no waiting on it."""

from __future__ import annotations

import threading
from collections.abc import Iterator

import pytest

from arc_editor.ui.owner import Owner, OwnerError, owned

TIMEOUT_S = 10.0


@pytest.fixture
def owner() -> Iterator[Owner]:
    running = Owner(name="test-owner")
    yield running
    running.stop()


def test_commands_run_in_order_on_one_thread(owner: Owner) -> None:
    seen: list[tuple[int, int]] = []
    for index in range(200):
        owner.post(lambda i=index: seen.append((i, threading.get_ident())))
    owner.drain(TIMEOUT_S)
    assert [i for i, _ in seen] == list(range(200))
    assert len({ident for _, ident in seen}) == 1 != threading.get_ident()


def test_call_returns_results_and_raises_what_the_command_raised(owner: Owner) -> None:
    assert owner.call(lambda: 41 + 1) == 42
    with pytest.raises(ZeroDivisionError):
        owner.call(lambda: 1 / 0)
    errors: list[BaseException] = []
    owner.on_error = errors.append
    owner.call(lambda: None)  # an awaited failure above never reached on_error
    assert errors == []
    owner.post(lambda: 1 / 0)  # a posted one does, and the owner carries on
    assert owner.call(lambda: "alive") == "alive"
    assert len(errors) == 1 and isinstance(errors[0], ZeroDivisionError)


def test_a_command_may_call_the_owner_inline(owner: Owner) -> None:
    class Counter:
        def __init__(self) -> None:
            self.owner, self.value = owner, 0

        @owned
        def bump(self) -> int:
            self.value += 1
            return self.value

        @owned
        def bump_twice(self) -> int:
            self.bump()  # on the owner thread: inline, no wait on itself
            return self.bump()

    counter = Counter()
    assert counter.bump_twice() == 2


def test_a_job_never_waits_for_the_owner(owner: Owner) -> None:
    outcome: list[object] = []
    done = threading.Event()

    def job() -> str:
        owner.call(lambda: None)  # refused: the owner may be waiting for this job
        return "unreachable"

    def finished(result: object, error: BaseException | None) -> None:
        outcome.append((result, type(error)))
        done.set()

    owner.post(lambda: owner.submit(job, finished))
    assert done.wait(TIMEOUT_S)
    assert outcome == [(None, OwnerError)]


def test_a_job_reports_back_whatever_it_raises(owner: Owner) -> None:
    results: list[tuple[object, object]] = []
    both = threading.Event()

    def finished(result: object, error: BaseException | None) -> None:
        assert owner.on_owner_thread  # outcomes are applied by the owner
        results.append((result, None if error is None else str(error)))
        if len(results) == 2:
            both.set()

    def broken() -> None:
        raise KeyError("not our error type")

    owner.submit(lambda: "fine", finished)
    owner.submit(broken, finished)
    assert both.wait(TIMEOUT_S)
    assert sorted(results, key=str) == sorted(
        [("fine", None), (None, "'not our error type'")], key=str
    )


def test_render_hooks_run_once_the_queue_is_drained(owner: Owner) -> None:
    gate = threading.Event()
    renders: list[int] = []
    applied: list[int] = []
    owner.after_commands.append(lambda: renders.append(len(applied)))
    owner.post(lambda: gate.wait(TIMEOUT_S))
    for index in range(50):
        owner.post(lambda i=index: applied.append(i))
    gate.set()
    owner.drain(TIMEOUT_S)
    assert 50 in renders and len(renders) < 10  # batched, not one render per command


def test_after_stop_nothing_is_accepted() -> None:
    owner = Owner(name="stopping")
    owner.post(lambda: None)
    owner.stop()
    with pytest.raises(OwnerError):
        owner.call(lambda: None)
    assert owner.stopped
