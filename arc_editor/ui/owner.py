"""The one owner of the editor's state: a single thread that runs commands from a queue.

Why a thread and not a lock: viser runs GUI callbacks on a thread pool, jobs (rebuild, relearn,
plan) run on workers, and the renderer calls into viser. With locks, any code path that calls out
while holding one — a controller method that syncs the GUI, a job that installs its result — can
deadlock against a callback waiting for the same lock (it did: two overlapping clicks froze every
tab). Here nothing is ever held:

- **Only the owner thread touches session state** (draft, model, selection, session path,
  preview, scene state). It takes commands one at a time from a FIFO queue; between commands it
  may call :attr:`Owner.after_commands` (the app renders there). It holds no lock while it runs a
  command or calls into viser, so there is nothing for anyone to wait on.
- **Everyone else posts.** GUI callbacks :meth:`Owner.post` a command and return at once. Scripts
  and tests :meth:`Owner.call` a command and wait for its result; the owner never waits for them,
  so the wait cannot close a cycle. ``call`` from the owner thread itself runs inline (a command
  may use any public method), and ``call`` from a job worker is refused: jobs only post.
- **Jobs are values.** :meth:`Owner.submit` runs a pure function on a worker and posts its result
  back as a command; the command decides, on the owner thread, whether the result is still current
  (see :class:`~arc_editor.lfd.editing.SkillEditor` generations). A job never touches state.

A deadlock therefore needs code that blocks inside a command on something another thread gives
only after the owner runs again — the one such call, ``call`` from a worker, raises.
"""

from __future__ import annotations

import functools
import queue
import threading
import traceback
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, TypeVar

from arc_editor.errors import ArcEditorError

T = TypeVar("T")
_STOP = object()


class OwnerError(ArcEditorError):
    """A command was posted in a way that could deadlock, or after the owner stopped."""


class Owner:
    """A command queue served by one thread, plus a worker pool for jobs."""

    def __init__(self, name: str = "arc-editor-owner", *, workers: int = 2) -> None:
        self._queue: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self._jobs = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="arc-job")
        self._background = ThreadPoolExecutor(max_workers=1, thread_name_prefix="arc-background")
        """Its own lane for work nobody waits on (path certification), so it never takes the
        worker a rebuild, relearn or plan needs."""
        self._job_threads: set[int] = set()
        self._job_threads_lock = threading.Lock()  # guards only the set above, never held out
        self.after_commands: list[Callable[[], None]] = []
        """Called on the owner thread whenever the queue has been drained (e.g. render)."""
        self.on_error: Callable[[BaseException], None] = _print_error
        """Called on the owner thread with an exception a posted command raised."""
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ posting
    @property
    def stopped(self) -> bool:
        return self._stopped

    @property
    def on_owner_thread(self) -> bool:
        return threading.get_ident() == self._thread.ident

    def post(self, command: Callable[[], Any]) -> Future[Any]:
        """Queue ``command`` and return at once; its future holds the result or the exception
        (which also reaches :attr:`on_error` unless someone asked for the future's result)."""
        future: Future[Any] = Future()
        if self._stopped:
            future.set_exception(OwnerError("the editor has stopped"))
            return future
        self._queue.put((command, future))
        return future

    def call(self, command: Callable[[], T], timeout: float | None = 120.0) -> T:
        """Run ``command`` on the owner thread and return its result (raising what it raised).

        Inline on the owner thread; refused on a job worker (a worker that waits for the owner
        while the owner waits for the job's result could deadlock).
        """
        if self.on_owner_thread:
            return command()
        if threading.get_ident() in self._job_threads:
            raise OwnerError("a job may post to the editor but never wait for it")
        future = self.post(command)
        future.arc_awaited = True  # type: ignore[attr-defined]
        return future.result(timeout)

    def submit(
        self,
        job: Callable[[], T],
        done: Callable[[T | None, BaseException | None], None],
        *,
        background: bool = False,
    ) -> Future[T]:
        """Run ``job`` on a worker (``background``: on the one-worker background lane); then post
        ``done(result, error)`` to the owner.

        ``done`` always runs exactly once, with the job's exception if it raised anything at
        all (not only our own errors), so a job can never leave a progress bar running.
        """

        def work() -> T:
            ident = threading.get_ident()
            with self._job_threads_lock:
                self._job_threads.add(ident)
            try:
                result = job()
            except BaseException as exc:
                # bound now: Python unbinds ``exc`` when the except block ends
                self.post(lambda failure=exc: done(None, failure))
                raise
            finally:
                with self._job_threads_lock:
                    self._job_threads.discard(ident)
            self.post(lambda: done(result, None))
            return result

        return (self._background if background else self._jobs).submit(work)

    def drain(self, timeout: float = 120.0) -> None:
        """Wait until every command posted before this call has run (for scripts and tests)."""
        if not self.on_owner_thread:
            self.call(lambda: None, timeout)

    # ------------------------------------------------------------------ the thread
    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is _STOP:
                return
            self._execute(item)
            while True:  # drain what is queued before rendering once
                try:
                    item = self._queue.get_nowait()
                except queue.Empty:
                    break
                if item is _STOP:
                    return
                self._execute(item)
            for hook in list(self.after_commands):
                try:
                    hook()
                except Exception as exc:  # a render bug must not stop the editor
                    self.on_error(exc)

    def _execute(self, item: tuple[Callable[[], Any], Future[Any]]) -> None:
        command, future = item
        try:
            result = command()
        except BaseException as exc:
            future.set_exception(exc)
            if not getattr(future, "arc_awaited", False):
                self.on_error(exc)
            return
        future.set_result(result)

    def stop(self, timeout: float = 5.0) -> None:
        """Finish the queued commands, stop the thread and the job pool (running jobs finish)."""
        if self._stopped:
            return
        self._stopped = True
        self._queue.put(_STOP)
        if not self.on_owner_thread:
            self._thread.join(timeout)
        self._jobs.shutdown(wait=False, cancel_futures=True)
        self._background.shutdown(wait=False, cancel_futures=True)


def _print_error(exc: BaseException) -> None:
    traceback.print_exception(exc)


def owned(method: Callable[..., T]) -> Callable[..., T]:
    """Make a controller method run on its owner thread (``self.owner``), whoever calls it.

    On the owner thread it runs inline; elsewhere (scripts, tests) it waits for the owner. GUI
    callbacks do not wait: they :meth:`Owner.post` the call instead.
    """

    @functools.wraps(method)
    def wrapper(self: Any, *args: Any, **kwargs: Any) -> T:
        return self.owner.call(lambda: method(self, *args, **kwargs))

    return wrapper
