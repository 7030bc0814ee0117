"""The Dask driver on a local cluster of two worker processes: the CLI's table and summary,
also when a worker is killed mid-run."""

from __future__ import annotations

import json
import os
import pathlib
import signal
import threading
import time

import pytest

distributed = pytest.importorskip("distributed")

from eigengyro.dask import run_population  # noqa: E402

from conftest import SPEC  # noqa: E402

TIMING = {"devices_per_second", "threads", "wall_seconds"}


def strip(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in TIMING}


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as c:
        yield c


def test_local_cluster_gives_the_cli_result(client, cli_run: pathlib.Path) -> None:
    res = run_population(SPEC, client, chunk_size=37)
    assert res.table == (cli_run / "devices.csv").read_text()
    cli = json.loads((cli_run / "summary.json").read_text())
    assert strip(res.summary) == strip(cli)
    assert res.summary["threads"] == 2


def test_a_killed_worker_changes_nothing(client, cli_run: pathlib.Path) -> None:
    """SIGKILL one worker process once results have started to come in: the nanny restarts
    it, the scheduler reruns its chunks elsewhere, and the gathered table is the CLI's."""
    pids = client.run(os.getpid)
    state = {}

    def progress(dask_scheduler) -> tuple:
        tasks = [t for t in dask_scheduler.tasks.values() if str(t.key).startswith("_chunk")]
        return (
            sum(t.state == "memory" for t in tasks),
            len(tasks),
            [t.processing_on.address for t in tasks if t.processing_on is not None],
        )

    def killer() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            done, total, busy = client.run_on_scheduler(progress)
            if done >= 2 and busy:
                state["done_at_kill"], state["total"] = done, total
                os.kill(pids[busy[0]], signal.SIGKILL)
                return
            time.sleep(0.005)

    t = threading.Thread(target=killer)
    t.start()
    # Small chunks: many tasks, so the kill lands while most are still to run.
    res = run_population(SPEC, client, chunk_size=4)
    t.join()
    assert "done_at_kill" in state, "the worker was killed while chunks were running"
    assert state["done_at_kill"] < state["total"]
    assert res.table == (cli_run / "devices.csv").read_text()
    cli = json.loads((cli_run / "summary.json").read_text())
    assert strip(res.summary) == strip(cli)
