"""The Python API against the CLI's numbers, bit for bit."""

from __future__ import annotations

import csv
import io
import json
import math
import pathlib

import numpy as np
import pytest

import eigengyro
from eigengyro import population

from conftest import SPEC, run_cli

# Summary keys that describe how a table was computed, not what it holds.
TIMING = {"devices_per_second", "threads", "wall_seconds"}


def same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def test_analyze_matches_the_cli() -> None:
    params = {"split_ppm": 50.0, "misalignment_deg": 20.0, "alpha_resolution": 0.004}
    sets = [a for k, v in params.items() for a in ("--set", f"{k}={v}")]
    cli = json.loads(run_cli("analyze", "--json", *sets).stdout)
    py = eigengyro.analyze(params)
    assert list(py) == list(cli)
    for k, v in cli.items():
        assert py[k] == v, k


def test_gyro_run_matches_the_cli(tmp_path: pathlib.Path) -> None:
    rate = math.radians(20.0)
    out = tmp_path / "sim.csv"
    run_cli("simulate", "--rate-deg-s", "20", "--duration", "0.05", "--step", "1e-3", "--out", str(out))
    rows = list(csv.DictReader(out.open()))[1:]
    g = eigengyro.Gyro({"rate": rate})
    res = g.run(np.full(len(rows), rate), 1e-3)
    assert g.time == pytest.approx(0.05)
    for name in ["rate_estimate", "quadrature_estimate", "i_sense", "drive_frequency"]:
        assert res[name].dtype == np.float64 and res[name].shape == (len(rows),)
        cli = np.array([float(r[name]) for r in rows])
        assert np.array_equal(res[name], cli), name
    assert np.array_equal(res["time"], np.array([float(r["t"]) for r in rows]))
    assert res["pll_locked"].dtype == bool and res["pll_locked"].all()
    # 20 deg/s within 1e-3 of full scale once settled.
    assert abs(res["rate_estimate"][-1] - rate) < 1e-3 * rate


def test_population_matches_the_cli(spec_file: pathlib.Path, cli_run: pathlib.Path) -> None:
    table_text = (cli_run / "devices.csv").read_text()
    n = population.devices(spec_file)
    # Any order of indices gives the same table.
    lines = population.rows(SPEC, reversed(range(n)))
    assert population.table(SPEC, lines) == table_text
    cli_rows = list(csv.DictReader(io.StringIO(table_text)))
    devices = population.run(spec_file, reversed(range(n)))
    assert [d["index"] for d in devices] == list(reversed(range(n)))
    failed = 0
    for d in devices:
        row = cli_rows[d["index"]]
        assert int(row["index"]) == d["index"]
        for k, v in d["parameters"].items():
            assert same(float(row[f"param.{k}"]), v), k
        if d["failure"] is None:
            assert row["failure"] == ""
            for k, v in d["figures"].items():
                assert same(float(row[k]), v), k
        else:
            failed += 1
            assert row["failure"] == d["failure"] and d["figures"] == {}
            assert "motional_resistance" in d["failure"]
        for k, v in d["passed"].items():
            assert row[f"pass.{k}"] == str(v).lower(), k
        assert row["pass"] == str(d["pass"]).lower()
    assert failed > 0, "the spec draws some invalid devices"
    cli_summary = json.loads((cli_run / "summary.json").read_text())
    py_summary = population.summary_dict(SPEC, table_text, 1.0, 2)
    assert {k: v for k, v in py_summary.items() if k not in TIMING} == {
        k: v for k, v in cli_summary.items() if k not in TIMING
    }
    # numpy's percentiles of the table agree with the summary's.
    q = np.array([float(r["split_after_tuning_ppm"]) for r in cli_rows if r["failure"] == ""])
    p5, p50, p95 = np.percentile(q, [5, 50, 95])
    got = cli_summary["percentiles"]["split_after_tuning_ppm"]
    assert got["p50"] == pytest.approx(p50, rel=1e-12)
    assert got["p5"] == pytest.approx(p5, rel=1e-12) and got["p95"] == pytest.approx(p95, rel=1e-12)


def test_errors_are_typed_and_carry_the_message() -> None:
    with pytest.raises(eigengyro.ParameterError, match="unknown parameter `splitt`"):
        eigengyro.analyze({"splitt": 1.0})
    with pytest.raises(eigengyro.ParameterError, match="quality_factor"):
        eigengyro.Gyro({"quality_factor": -5.0})
    with pytest.raises(eigengyro.SpecError, match="line 3: unknown figure `nope`"):
        population.run("devices = 2\n[criteria]\nnope = [0, 1]\n", [0])
    assert issubclass(eigengyro.SpecError, eigengyro.EigenGyroError)
    with pytest.raises(eigengyro.TableError):
        population.summary(SPEC, "index\n", 1.0, 1)
