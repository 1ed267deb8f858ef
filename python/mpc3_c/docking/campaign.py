"""Monte Carlo campaigns: independent runs mapped over a ``concurrent.futures`` executor.

The executor is a process pool by default or a ``dask.distributed`` cluster (``Client.get_executor``);
the runs are the same either way, because run i depends only on (scenario, seed, i, options). The
results come back ordered by i, whatever order the workers finish in.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from typing import Iterator, List, Optional, Tuple

from .scenario import Scenario
from .simulation import RunOptions, RunResult, run


@contextlib.contextmanager
def executor(workers: int, dask_address: Optional[str] = None) -> Iterator[Tuple[Executor, str]]:
    """(executor, description): a process pool of ``workers`` processes, or with ``dask_address``
    a dask.distributed client's executor ('local' starts a LocalCluster of ``workers`` single-
    threaded worker processes; anything else is a scheduler address whose workers can import
    mpc3_c)."""
    if dask_address is None:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            yield pool, f"process pool, {workers} worker{'s' if workers != 1 else ''}"
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - dask is installed where the tests run
        raise RuntimeError("--dask needs dask.distributed: pip install 'dask[distributed]'") from exc
    with contextlib.ExitStack() as stack:
        if dask_address == "local":
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None))
            client = stack.enter_context(Client(cluster))
            where = f"dask LocalCluster, {workers} worker{'s' if workers != 1 else ''}"
        else:
            client = stack.enter_context(Client(dask_address, timeout="10s"))
            where = f"dask cluster at {dask_address}"
        yield client.get_executor(), where


def run_campaign(scenario: Scenario, runs: int, seed: int, options: RunOptions, pool: Executor,
                 progress: bool = True, trace_first: bool = True) -> List[RunResult]:
    """Runs 0..runs-1 of ``seed`` on ``pool`` (run 0 with its full trace if ``trace_first``), with
    a progress bar on stderr when that is a terminal (a log gets the summary only)."""
    from tqdm import tqdm

    futures = {}
    for i in range(runs):
        opts = dataclasses.replace(options, trace=options.trace or (trace_first and i == 0))
        futures[pool.submit(run, scenario, seed, i, opts)] = i
    results: List[Optional[RunResult]] = [None] * runs
    with tqdm(total=runs, desc=f"{scenario.name} runs", unit="run",
              disable=None if progress else True, mininterval=0.5, dynamic_ncols=True) as bar:
        for future in as_completed(futures):
            results[futures[future]] = future.result()
            bar.update(1)
    return results  # type: ignore[return-value]


def default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))
