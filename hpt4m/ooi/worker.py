"""A worker thread that runs the newest job off the frame loop: the OOI stage's slice searches and candidate passes.

`LatestWorker(run, name=...)`: `submit(job)` hands over a job; one runs at a time, and a job submitted while an
earlier one still waits to start replaces it (`dropped` counts those: only the newest frame matters). Finished
results are collected with `poll()`, oldest first. `mode="sync"` runs each job at once on the caller's thread,
for tests and evaluations.

The thread starts with the first job and ends when no job is left, so that a worker nobody closes holds no
thread; `daemon=False` makes the interpreter wait for a running job at exit instead of killing it inside
OpenCV or Open3D, which aborts the process ("terminate called without an active exception").
"""

from __future__ import annotations

import threading
import time
from typing import Callable, Generic, Optional, TypeVar

from ..errors import ConfigError

Job = TypeVar("Job")
Result = TypeVar("Result")

MODES = ("async", "sync")


class LatestWorker(Generic[Job, Result]):
    """Runs `run(job)` for the newest submitted job on a thread of its own (async) or inline (sync).

    run: the work; a None result is no result (a job that reported its own failure). An exception a job raises
    in async mode is kept in `errors` (newest last, the last 16) as "<describe(job)>: <type>: <message>" and the
    worker goes on; in sync mode it reaches the caller. on_result: called with each result as it finishes (on
    the worker's thread in async mode), before poll() can return it.
    """

    def __init__(self, run: Callable[[Job], Optional[Result]], *, name: str, mode: str = "async", daemon: bool = True,
                 keep: int = 64, describe: Callable[[Job], str] = repr,
                 on_result: Optional[Callable[[Result], None]] = None) -> None:
        if mode not in MODES:
            raise ConfigError(f"worker mode must be async or sync, got {mode!r}")
        self.name, self.mode, self.daemon = name, mode, daemon
        self.errors: list[str] = []  # failures of async jobs (the worker keeps running)
        self.dropped = 0  # jobs replaced before they started
        self._run, self._describe, self._on_result, self._keep = run, describe, on_result, keep
        self._cv = threading.Condition()
        self._pending: Optional[Job] = None
        self._has_pending = False  # a pending job may itself be None
        self._done: list[Result] = []
        self._busy = False
        self._closed = False
        self._thread: Optional[threading.Thread] = None

    # ------------------------------------------------------------ the caller's side
    def submit(self, job: Job) -> Optional[Result]:
        """Queue `job` (async: returns None) or run it (sync: returns its result)."""
        if self.mode == "sync":
            res = self._run(job)
            if res is not None:
                with self._cv:
                    self._finish(res)
            return res
        with self._cv:
            if self._closed:
                raise RuntimeError(f"worker {self.name} is closed")
            if self._has_pending:
                self.dropped += 1
            self._pending, self._has_pending = job, True
            if self._thread is None:
                self._thread = threading.Thread(target=self._work, name=self.name, daemon=self.daemon)
                self._thread.start()
            self._cv.notify_all()
        return None

    @property
    def busy(self) -> bool:
        """A job is running or waiting."""
        with self._cv:
            return self._busy or self._has_pending

    @property
    def closed(self) -> bool:
        with self._cv:
            return self._closed

    def poll(self) -> list[Result]:
        """Finished results not collected yet, oldest first."""
        with self._cv:
            out, self._done = self._done, []
            return out

    def wait(self, timeout: Optional[float] = 10.0) -> bool:
        """Block until no job is running or waiting (True) or `timeout` seconds pass (False; None: no limit)."""
        end = None if timeout is None else time.monotonic() + timeout
        with self._cv:
            while self._busy or self._has_pending:
                left = None if end is None else end - time.monotonic()
                if left is not None and left <= 0:
                    return False
                self._cv.wait(left)
            return True

    def close(self, timeout: float = 10.0) -> None:
        """Drop a job not started yet and stop (a running job finishes first, within `timeout` seconds)."""
        with self._cv:
            self._closed = True
            self._pending, self._has_pending = None, False
            thread = self._thread
            self._cv.notify_all()
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=timeout)

    # ------------------------------------------------------------ the worker's side
    def _finish(self, res: Result) -> None:
        self._done.append(res)
        del self._done[:-self._keep]  # an uncollected backlog is bounded
        if self._on_result is not None:
            self._on_result(res)

    def _work(self) -> None:
        while True:
            with self._cv:
                if not self._has_pending or self._closed:
                    self._thread = None  # under the lock: a submit after this starts a new thread
                    self._cv.notify_all()
                    return
                job, self._pending, self._has_pending, self._busy = self._pending, None, False, True
            try:
                res = self._run(job)
            except Exception as e:  # a failing job must not kill the worker; its owner reports it
                res = None
                self.errors.append(f"{self._describe(job)}: {type(e).__name__}: {e}")
                del self.errors[:-16]
            with self._cv:
                self._busy = False
                if res is not None:
                    self._finish(res)
                self._cv.notify_all()
