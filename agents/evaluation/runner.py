"""The local backend: races in parallel worker processes (spawn; one SUMO each).

The parent hands out one task at a time per worker over a pipe, preferring tasks of
the cell a worker raced last (it keeps that world). It watches every worker's pipe and
process sentinel, so it knows which race a dead worker held: that worker is replaced
and the race retried once, then recorded as failed - never dropped. A race that raises
in the worker is retried once the same way.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

from agents.evaluation.results import Identity
from agents.runs.cell import Cell
from cosim.errors import SimulationError

MAX_TRIES = 2  # a race is tried at most twice (one retry)


@dataclass(frozen=True)
class RaceBatch:
    """What a backend runs: `tasks` over `cells`, at most `workers` races at a time, each
    writing its files under `out_dir`; `on_row(row)` gets each finished race's row (status
    ok or failed) in completion order, in the calling process."""

    tasks: Sequence[Identity]
    cells: dict[str, Cell]
    workers: int
    out_dir: str
    on_row: Callable[[dict[str, Any]], None]

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise ValueError(f"workers must be at least 1, got {self.workers}")


@dataclass
class _Worker:
    number: int
    proc: Any  # multiprocessing.process.BaseProcess
    conn: Connection
    task: Identity | None = None
    last_cell: str | None = None


class TaskQueue:
    """Pending races grouped by cell (in the given order), with per-race try counts."""

    def __init__(self, tasks: Sequence[Identity]):
        self.by_cell: dict[str, deque[Identity]] = {}
        for t in tasks:
            self.by_cell.setdefault(t[0], deque()).append(t)
        self.tries: dict[Identity, int] = {}

    def __len__(self) -> int:
        return sum(len(q) for q in self.by_cell.values())

    def take(self, prefer: str | None) -> Identity | None:
        """The next race, of cell `prefer` if it has one left (None when empty)."""
        if prefer is not None and self.by_cell.get(prefer):
            return self.by_cell[prefer].popleft()
        for q in self.by_cell.values():
            if q:
                return q.popleft()
        return None

    def retry(self, task: Identity) -> bool:
        """Count a failed try of `task`; put it back first in line if it may try again."""
        self.tries[task] = self.tries.get(task, 0) + 1
        if self.tries[task] >= MAX_TRIES:
            return False
        self.by_cell.setdefault(task[0], deque()).appendleft(task)
        return True


def failed_row(cell: Cell, task: Identity, error: str) -> dict[str, Any]:
    """The row of a race that could not be run (results contract)."""
    return {"cell": task[0], "label": cell.label, "seed": task[1], "race": task[2],
            "status": "failed", "error": " ".join(error.split())}  # fmt: skip


class _LocalPool:
    """The worker processes of one `run_local` call and the races they hold."""

    def __init__(self, batch: RaceBatch):
        self.ctx = mp.get_context("spawn")
        self.queue = TaskQueue(batch.tasks)
        self.batch = batch
        self.left = len(batch.tasks)
        self.pool: list[_Worker] = []
        self.started = 0
        self.idle_deaths = 0

    def spawn(self) -> None:
        """Start one more worker process."""
        from agents.evaluation.worker import worker_main

        self.started += 1
        parent, child = self.ctx.Pipe(duplex=True)
        proc = self.ctx.Process(target=worker_main, args=(child, self.started, self.batch.out_dir),
                                name=f"coopdrive-eval-{self.started}", daemon=True)  # fmt: skip
        proc.start()
        child.close()  # only the worker holds its end: its death closes the pipe
        self.pool.append(_Worker(self.started, proc, parent))

    def finish(self, w: _Worker, row: dict[str, Any]) -> None:
        """A race of `w` is done (ok or failed for good): hand its row on."""
        w.task = None
        self.left -= 1
        self.batch.on_row(row)

    def died(self, w: _Worker) -> None:
        """`w` exited: retry its race (or record it as failed), give up on idle deaths."""
        self.pool.remove(w)
        w.proc.join(timeout=5)
        w.conn.close()
        code = w.proc.exitcode
        if w.task is None:
            self.idle_deaths += 1
            if self.idle_deaths > 2 * self.batch.workers:
                raise SimulationError(f"evaluation workers keep exiting at start (exit "
                                      f"status {code}); nothing to retry")  # fmt: skip
        elif not self.queue.retry(w.task):
            task, w.task = w.task, None
            self.finish(w, failed_row(self.batch.cells[task[0]], task, f"worker process died (exit "
                        f"status {code}) on each of {MAX_TRIES} tries"))  # fmt: skip

    def hand_out(self) -> None:
        """Give every idle worker a task (of the cell it last raced, if any is left)."""
        for w in self.pool:
            task = self.queue.take(w.last_cell) if w.task is None else None
            if task is None:
                continue
            try:
                w.conn.send((self.batch.cells[task[0]], task[1], task[2]))
                w.task, w.last_cell = task, task[0]
            except (BrokenPipeError, OSError):  # it just died idle: its sentinel says so
                self.queue.by_cell[task[0]].appendleft(task)

    def collect(self) -> None:
        """Wait for a row or a death; handle every worker that has one."""
        pool = self.pool
        ready = set(wait([w.conn for w in pool] + [w.proc.sentinel for w in pool]))
        for w in list(pool):
            if w.conn in ready:
                try:
                    row = w.conn.recv()
                except (EOFError, OSError):
                    self.died(w)
                    continue
                task = w.task
                if task is None:
                    continue
                if row.get("status") == "error":
                    w.task = None
                    if not self.queue.retry(task):
                        self.finish(w, failed_row(self.batch.cells[task[0]], task, row["error"]))
                else:
                    self.finish(w, row)
            elif w.proc.sentinel in ready and not w.conn.poll():
                self.died(w)

    def run(self) -> None:
        """Until every task has a row; workers replaced as they die."""
        for _ in range(min(self.batch.workers, self.left)):
            self.spawn()
        while self.left:
            self.hand_out()
            self.collect()
            busy = sum(w.task is not None for w in self.pool)
            while len(self.pool) < min(self.batch.workers, len(self.queue) + busy):
                self.spawn()


def run_local(batch: RaceBatch) -> None:
    """Run the batch's races on `batch.workers` local processes."""
    pool = _LocalPool(batch)
    try:
        pool.run()
    except BaseException:
        _stop(pool.pool, now=True)  # Ctrl-C or an error: do not wait for races in flight
        raise
    _stop(pool.pool, now=False)


def _stop(pool: list[_Worker], now: bool) -> None:
    """Stop every worker: ask and wait (`now` false), or kill at once."""
    for w in pool:
        if now:
            w.proc.kill()
            continue
        with contextlib.suppress(BrokenPipeError, OSError):
            w.conn.send(None)
    for w in pool:
        w.proc.join(timeout=10)
        if w.proc.is_alive():
            w.proc.kill()
            w.proc.join(timeout=5)
        w.conn.close()
