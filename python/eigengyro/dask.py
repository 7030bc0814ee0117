"""Population studies on a ``dask.distributed`` cluster.

:func:`run_population` maps chunks of device indices over the cluster's workers, each
chunk computed by the Rust pipeline on a worker (the GIL released), and gathers the same
``devices.csv`` and ``summary.json`` the CLI writes. A device depends only on the spec and
``(seed, index)``, so a chunk that Dask reruns elsewhere (a worker lost mid-run) gives the
same rows. Only a ``LocalCluster`` is tested here; any ``distributed.Client`` works, e.g.
``Client("tcp://scheduler:8786")`` or a ``dask_jobqueue.SLURMCluster``.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Dict, List, Optional

from . import population

if TYPE_CHECKING:  # pragma: no cover
    from distributed import Client

__all__ = ["run_population", "PopulationResult"]


@dataclass(frozen=True)
class PopulationResult:
    """A gathered study: ``table`` is ``devices.csv``'s text, ``summary_json`` that of
    ``summary.json`` (``summary`` parsed)."""

    table: str
    summary_json: str

    @property
    def summary(self) -> Dict[str, object]:
        return json.loads(self.summary_json)

    def write(self, out_dir: "os.PathLike[str] | str") -> None:
        """Write ``devices.csv`` and ``summary.json`` into ``out_dir`` (created)."""
        os.makedirs(out_dir, exist_ok=True)
        with open(os.path.join(out_dir, "devices.csv"), "w", encoding="utf-8", newline="") as f:
            f.write(self.table)
        with open(os.path.join(out_dir, "summary.json"), "w", encoding="utf-8", newline="") as f:
            f.write(self.summary_json)


def _chunk(spec: str, first: int, end: int) -> List[str]:
    """The table lines of devices ``first..end`` (runs on a worker)."""
    return population.rows(spec, range(first, end))


def run_population(
    spec: population.SpecLike,
    client: "Client",
    chunk_size: int = 1000,
    devices: Optional[int] = None,
) -> PopulationResult:
    """Evaluate every device of ``spec`` (or the first ``devices``) on ``client``'s cluster.

    The indices are cut into chunks of ``chunk_size``, mapped with ``client.map`` (not
    pure: each chunk is computed once, and again only if Dask must reschedule it), gathered
    and assembled in index order. ``threads`` in the summary is the cluster's total worker
    threads at the start, ``wall_seconds`` the wall time from submission to the last result.
    """
    if chunk_size < 1:
        raise ValueError("chunk_size must be at least 1")
    text = population.spec_text(spec)
    n = population.devices(text) if devices is None else int(devices)
    if n < 1:
        raise ValueError("devices must be at least 1")
    bounds = [(a, min(a + chunk_size, n)) for a in range(0, n, chunk_size)]
    threads = sum(client.nthreads().values())
    started = time.perf_counter()
    futures = client.map(
        _chunk,
        [text] * len(bounds),
        [a for a, _ in bounds],
        [b for _, b in bounds],
        pure=False,
    )
    lines = [line for chunk in client.gather(futures) for line in chunk]
    wall = time.perf_counter() - started
    table = population.table(text, lines)
    return PopulationResult(table, population.summary(text, table, wall, max(threads, 1)))
