"""Shared fixtures of the wheel's tests: the CLI binary (``EIGENGYRO_BIN``, set by
``cargo xtask test``), a small population spec and the CLI's outputs for it."""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest

# 400 devices: the process spread, plus a motional resistance wide enough that some
# drawn devices are invalid (R <= 0) and must come back as failed rows.
SPEC = """\
devices = 400
seed = 7
operation = "eigenmode"
noise_seconds = 0
[parameters]
split_ppm = { normal = [107.0, 40.0] }
misalignment_deg = { uniform = [0.0, 45.0] }
quality_factor = { lognormal = [6300.0, 0.05] }
cross_damping_ppm = { truncated_normal = [0.0, 20.0, -60.0, 60.0] }
motional_resistance = { normal = [1082.0, 400.0] }
alpha_resolution = 0.008
[criteria]
split_after_tuning_ppm = [0.0, 1.0]
quadrature_reduction_db = [30.0, 1e9]
scale_factor_nA_per_dps = [1.5, 1.75]
"""


def cli() -> str:
    exe = os.environ.get("EIGENGYRO_BIN")
    if not exe or not pathlib.Path(exe).exists():
        pytest.skip("EIGENGYRO_BIN (the eigengyro binary) is not set; run `cargo xtask test`")
    return exe


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([cli(), *args], check=True, capture_output=True, text=True)


@pytest.fixture(scope="session")
def spec_file(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    path = tmp_path_factory.mktemp("spec") / "spec.toml"
    path.write_text(SPEC)
    return path


@pytest.fixture(scope="session")
def cli_run(spec_file: pathlib.Path, tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    """``eigengyro population SPEC --out DIR --threads 2``: its output directory."""
    out = tmp_path_factory.mktemp("cli")
    run_cli("population", str(spec_file), "--out", str(out), "--threads", "2")
    return out
