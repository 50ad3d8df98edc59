"""The Ray backend: the same race tasks on a Ray cluster (or a local Ray instance).

Ray is an optional extra (``pip install 'coopdrive[ray]'``). Each race is one Ray task
(one CPU); at most `workers` run at once. A task whose worker process dies is retried
once by Ray (``max_retries=1``), then recorded as failed; a race that raises is retried
once by resubmitting it. Rows come back to this process, which appends them exactly as
the local backend does. Every node needs coopdrive installed in the same environment.
"""

from __future__ import annotations

import os
from typing import Any

from agents.evaluation.results import Identity
from agents.evaluation.runner import MAX_TRIES, RaceBatch, TaskQueue, failed_row
from agents.evaluation.worker import CRASH_ENV
from cosim.errors import CoopDriveError


def import_ray() -> Any:
    """The `ray` module, or a one-line error saying how to install it."""
    try:
        import ray
    except ImportError:
        raise CoopDriveError(
            "--backend ray needs Ray, which is not installed: pip install 'coopdrive[ray]' "
            "(or pip install 'ray>=2.9'), or use --backend local"
        ) from None
    return ray


def run_ray(batch: RaceBatch, address: str | None = None) -> None:
    """Run the batch's races as Ray tasks, at most `batch.workers` at a time. `address`:
    a cluster to join (None: a local instance with `workers` CPUs, shut down at the end)."""
    ray = import_ray()
    from agents.evaluation.worker import ray_task

    env = {CRASH_ENV: os.environ[CRASH_ENV]} if os.environ.get(CRASH_ENV) else {}
    own = not ray.is_initialized()
    if own:
        try:
            ray.init(
                address=address,
                num_cpus=batch.workers if address is None else None,
                include_dashboard=False,
                log_to_driver=False,
                runtime_env={"env_vars": env} if env else None,
            )
        except (ConnectionError, RuntimeError, ValueError) as err:
            raise CoopDriveError(f"--ray-address {address}: cannot join the Ray cluster "
                                 f"({' '.join(str(err).split())[:200]})") from None  # fmt: skip
    remote = ray.remote(num_cpus=1, max_retries=MAX_TRIES - 1)(ray_task)
    queue = TaskQueue(batch.tasks)
    refs = {key: ray.put(cell) for key, cell in batch.cells.items()}
    flight: dict[Any, Identity] = {}
    try:
        while len(queue) or flight:
            while len(queue) and len(flight) < batch.workers:
                t = queue.take(None)
                if t is None:
                    break
                flight[remote.remote(refs[t[0]], t[1], t[2], batch.out_dir)] = t
            done, _ = ray.wait(list(flight), num_returns=1)
            for ref in done:
                task = flight.pop(ref)
                try:
                    row = ray.get(ref)
                except ray.exceptions.RayError as err:  # the worker died on both tries
                    first = str(err).strip().splitlines()[0] if str(err).strip() else ""
                    why = f"{type(err).__name__} on each of {MAX_TRIES} tries: {first[:300]}"
                    batch.on_row(failed_row(batch.cells[task[0]], task, why))
                    continue
                if row.get("status") == "error":
                    if not queue.retry(task):
                        batch.on_row(failed_row(batch.cells[task[0]], task, row["error"]))
                else:
                    batch.on_row(row)
    finally:
        for ref in flight:
            ray.cancel(ref, force=True)
        if own:
            ray.shutdown()
