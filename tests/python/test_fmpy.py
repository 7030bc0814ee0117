"""EigenGyro.fmu as fmpy users meet it: validation, simulate_fmu with a rate input, the
low-level FMU2Slave API with state rollback, both fidelities.

Run by `cargo xtask test` in a virtual environment it creates (fmpy from PyPI), after
`cargo xtask fmu` has written target/fmu/EigenGyro.fmu.
"""

import math
import os
import pathlib
import shutil
import tempfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU = pathlib.Path(os.environ.get("EIGENGYRO_FMU", ROOT / "target" / "fmu" / "EigenGyro.fmu"))
DPS = math.pi / 180.0


def test_fmu_validates_without_problems():
    assert FMU.exists(), f"{FMU} missing: run `cargo xtask fmu`"
    problems = validate_fmu(str(FMU))
    assert problems == [], problems


def test_description_has_the_contract_variables():
    md = read_model_description(str(FMU))
    names = {v.name: v for v in md.modelVariables}
    for name in ["rate", "alpha_in", "alpha_out", "tuning_gain", "temperature", "drive_voltage"]:
        assert names[name].causality == "input"
    for name in [
        "rate_estimate", "quadrature_estimate", "i_drive", "i_sense", "i_drive_amplitude",
        "i_sense_inphase", "i_sense_quadrature", "drive_frequency", "frequency_split", "pll_locked",
    ]:
        assert names[name].causality == "output"
    assert names["rate"].unit == "rad/s"
    assert names["temperature"].unit == "K"
    assert names["fidelity"].type == "Enumeration"
    assert md.coSimulation.canGetAndSetFMUstate
    assert md.coSimulation.canSerializeFMUstate
    assert md.coSimulation.canHandleVariableCommunicationStepSize


def rate_signal(t):
    """A 40 deg/s rate switched on at 2 ms, then a 100 Hz sine of 20 deg/s on top."""
    r = np.where(t >= 2e-3, 40.0, 0.0) + 20.0 * np.sin(2 * math.pi * 100.0 * t)
    return r * DPS


@pytest.mark.parametrize("fidelity", [1, 2])
def test_simulate_fmu_follows_a_rate_input(fidelity):
    stop = 0.03 if fidelity == 1 else 0.006
    t = np.linspace(0.0, stop, 601)
    signal = np.array(list(zip(t, rate_signal(t))), dtype=[("time", np.float64), ("rate", np.float64)])
    res = simulate_fmu(
        str(FMU),
        stop_time=stop,
        output_interval=1e-4,
        input=signal,
        start_values={"fidelity": fidelity},
        output=["rate_estimate", "quadrature_estimate", "pll_locked", "drive_frequency"],
    )
    assert res["pll_locked"].all()
    # The rate estimate follows the input through the mode-matched sense bandwidth
    # (first order, tau = 2Q/w0 = 0.637 ms): compare with the input filtered that way.
    tau = 2 * 6300 / (2 * math.pi * 3.15e6)
    ts = res["time"]
    true = rate_signal(ts)
    filt = np.zeros_like(true)
    for k in range(1, len(ts)):
        a = math.exp(-(ts[k] - ts[k - 1]) / tau)
        filt[k] = a * filt[k - 1] + (1 - a) * 0.5 * (true[k] + true[k - 1])
    settled = ts > 2e-3 + 6 * tau
    err = np.abs(res["rate_estimate"][settled] - filt[settled]).max()
    # The 1 kHz filter delays by ~0.22 ms: bound the mismatch of the first-order picture by
    # that delay times the largest slope of the signal (2π 100 Hz · 20 deg/s).
    assert err < 0.25e-3 * 2 * math.pi * 100 * 20 * DPS + 0.01 * 40 * DPS, err
    if fidelity == 1:
        # Averaged over whole periods of the 100 Hz sine, the 40 deg/s step reads within 1 %.
        late = (ts > 0.02) & (ts <= 0.03)
        assert abs(np.mean(res["rate_estimate"][late]) / DPS - 40.0) < 0.4


def test_scale_factor_and_bandwidth_as_designed():
    md = read_model_description(str(FMU))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = extract(str(FMU))
    try:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="sf")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        sf = fmu.getReal([vr["scale_factor"]])[0]
        # 1.62 nA/(deg/s) +- 2 % (DESIGN.md section 6).
        assert abs(sf * DPS * 1e9 - 1.62) < 0.02 * 1.62, sf
        # Rate bandwidth 250 Hz +- 3 %: the gain of a sinusoidal rate crosses 1/sqrt(2)
        # between 243 and 257 Hz (single pole at 250 Hz: 0.717 and 0.697; the 1 kHz filter
        # takes another 0.2 %). Each run settles 6 ms (~9 tau) and reads 4 whole periods.
        h = 2e-5
        t = 0.0
        gains = {}
        for f in (243.0, 257.0):
            state = fmu.getFMUstate()
            est, ts = [], []
            w = 2 * math.pi * f
            for k in range(int(round((6e-3 + 4 / f) / h))):
                fmu.setReal([vr["rate"]], [10 * DPS * math.sin(w * t)])
                fmu.doStep(t, h)
                t += h
                est.append(fmu.getReal([vr["rate_estimate"]])[0])
                ts.append(t)
            est, ts = np.array(est), np.array(ts)
            sel = slice(len(ts) - int(round(4 / f / h)), len(ts))
            amp = 2 * np.hypot((est[sel] * np.sin(w * ts[sel])).mean(), (est[sel] * np.cos(w * ts[sel])).mean())
            gains[f] = amp / (10 * DPS)
            fmu.setFMUstate(state)
            fmu.freeFMUstate(state)
            t = 0.0
        assert gains[243.0] > 1 / math.sqrt(2) > gains[257.0], gains
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)


@pytest.mark.parametrize("noise", [False, True])
@pytest.mark.parametrize("fidelity", [1, 2])
def test_fmu2slave_state_rollback_replays_bit_identically(fidelity, noise):
    md = read_model_description(str(FMU))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = extract(str(FMU))
    try:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="a%s%n")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setInteger([vr["fidelity"]], [fidelity])
        fmu.setBoolean([vr["noise"]], [noise])
        fmu.exitInitializationMode()
        h = 1e-4
        outs = [vr["rate_estimate"], vr["quadrature_estimate"], vr["i_drive"], vr["drive_frequency"]]

        def run(t0, n):
            rows = []
            t = t0
            for k in range(n):
                fmu.setReal([vr["rate"]], [0.5 * math.sin(1e3 * t)])
                fmu.doStep(t, h)
                t += h
                rows.append(fmu.getReal(outs))
            return rows

        run(0.0, 5)
        state = fmu.getFMUstate()
        blob = fmu.serializeFMUstate(state)
        first = run(5 * h, 10)
        fmu.setFMUstate(state)
        second = run(5 * h, 10)
        assert first == second
        restored = fmu.deSerializeFMUstate(blob)
        fmu.setFMUstate(restored)
        third = run(5 * h, 10)
        assert first == third
        fmu.freeFMUstate(state)
        fmu.freeFMUstate(restored)
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)


def noisy_run(seed, noise=True, stop=0.2):
    return simulate_fmu(
        str(FMU),
        stop_time=stop,
        output_interval=1e-4,
        start_values={"noise": noise, "seed": seed},
        output=["rate_estimate"],
    )["rate_estimate"]


def test_noise_is_seeded_and_has_the_designed_level():
    a, b, c = noisy_run(3), noisy_run(3), noisy_run(4)
    quiet = noisy_run(3, noise=False)
    assert np.array_equal(a, b), "the same seed must give the same output bit for bit"
    assert not np.array_equal(a, c)
    assert np.max(np.abs(quiet)) < 1e-9
    # White rate noise through the channel: sense-amplifier noise (one-sided 68.7 (deg/h)/rtHz)
    # through the 1 kHz Butterworth and the 10 kHz hold (noise bandwidth 1.080 kHz) and
    # Brownian noise (24.6) through the 250 Hz rate pole as well (0.325 kHz): 0.639 deg/s RMS. The
    # ~0.2 s run has ~400 independent samples at the filters' correlation time, so the RMS is
    # good to ~4 %; allow four of those. The flicker bias is nearly constant over 0.2 s: the
    # mean is removed.
    for x in (a, c):
        x = x[100:] / DPS
        rms = float(np.std(x))
        assert abs(rms / 0.639 - 1.0) < 0.15, rms
