"""The same sweep on Dask (``dask.distributed``): blocks of cases as tasks.

Each task runs ``blocks.compute_chunk`` (the same jitted kernel) on its block of the case
table, or for a frequency response the continuation of its block of chains; the blocks
are put back in order, so the Dataset equals the local run bit for bit.
"""

from __future__ import annotations

import contextlib
import logging
import warnings
from typing import Any

import numpy as np

from ..signals import signals_held
from .blocks import SweepSettings, compute_chunk, concatenate

#: Seconds to keep trying to reach a scheduler given by address.
CONNECT_TIMEOUT = 10.0


def distributed():
    """``dask.distributed``, or a ValueError that says how to install it."""
    try:
        import dask.distributed
    except ImportError:
        raise ValueError("running on Dask (a scheduler or a local cluster) needs Dask, "
                         "which is not installed: pip install '.[dask]' in the project's "
                         "folder, or pip install 'dask[distributed]'") from None
    return dask.distributed


def _client(scheduler: Any, stack: contextlib.ExitStack):
    Client, LocalCluster = distributed().Client, distributed().LocalCluster
    if isinstance(scheduler, Client):
        return scheduler
    if scheduler == "local":
        # an interrupt while the cluster starts would leave it half made (its own exit
        # hook then fails): signals wait until it is up and owned by ``stack``
        with signals_held():
            cluster = stack.enter_context(LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                dashboard_address=None, silence_logs=logging.ERROR,
                # no dashboard, and the scheduler's own HTTP server on a free loopback
                # port: on its default, 8787, any other cluster running makes distributed
                # warn that the port is taken
                scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}))
            return stack.enter_context(Client(cluster))
    if isinstance(scheduler, str):
        try:
            return stack.enter_context(Client(scheduler, timeout=CONNECT_TIMEOUT))
        except (OSError, TimeoutError) as err:
            raise ValueError(f"cannot reach the Dask scheduler {scheduler!r}: {err}") from None
    raise ValueError(f"scheduler must be an address, 'local' or a Client, got {scheduler!r}")


#: Tasks in flight per worker thread: enough to keep the workers busy, few enough that
#: the blocks waiting on the client stay a bounded amount of memory.
IN_FLIGHT = 4


def map_blocks(function, cases, args: tuple, scheduler: Any, *, chunk: int,
               progress=None, sink=None) -> list | None:
    """``function(block, *args)`` for the blocks of ``chunk`` rows of ``cases`` (an array
    of rows or a ``cases.CaseTable``, made block by block), as Dask tasks, a bounded
    number in flight; the results in the blocks' order, or each given to
    ``sink(first row, result)`` as it arrives (then None is returned and nothing kept).
    ``progress(rows done, rows)``.

    On an interrupt the tasks are cancelled and the cluster closed quietly (Dask's own
    warnings about the cancelled tasks are not shown), and the KeyboardInterrupt goes on.
    """
    from .blocks import as_table

    as_completed = distributed().as_completed

    table = as_table(cases)
    with contextlib.ExitStack() as stack:
        client = _client(scheduler, stack)
        futures = []
        try:
            starts = iter(range(0, table.n, chunk))
            parts: dict[int, Any] = {}
            first_row = {}
            limit = IN_FLIGHT * max(1, sum(client.nthreads().values()))

            def submit():
                start = next(starts, None)
                if start is None:
                    return None
                future = client.submit(function, table.rows(start, start + chunk), *args,
                                       pure=False)
                first_row[future.key] = start
                futures.append(future)
                return future

            pending = as_completed([f for f in (submit() for _ in range(limit)) if f])
            done = 0
            for future in pending:
                start = first_row.pop(future.key)
                result = future.result()
                future.release()
                if sink is None:
                    parts[start] = result
                else:
                    sink(start, result)
                done += min(chunk, table.n - start)
                if progress is not None:
                    progress(done, table.n)
                following = submit()
                if following is not None:
                    pending.add(following)
            return None if sink is not None else [parts[s] for s in sorted(parts)]
        except KeyboardInterrupt:
            logging.getLogger("distributed").setLevel(logging.CRITICAL)
            warnings.simplefilter("ignore")
            with signals_held():
                client.cancel(futures)
                stack.close()
            raise


def run_dask(cases, settings: SweepSettings, scheduler: Any, *, chunk: int, progress=None,
             sink=None) -> dict[str, np.ndarray] | None:
    """Run the blocks of ``cases`` as Dask tasks: gathered in order, or each given to
    ``sink`` as it returns (``map_blocks``)."""
    parts = map_blocks(compute_chunk, cases, (settings,), scheduler, chunk=chunk,
                       progress=progress, sink=sink)
    return None if sink is not None else concatenate(parts)
