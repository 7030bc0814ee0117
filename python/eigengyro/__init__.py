"""EigenGyro from Python: the mode-matched piezoelectric MEMS gyroscope model.

The numbers come from the same Rust library as the ``eigengyro`` command line and the FMU:

- :func:`analyze` -- the device figures of ``eigengyro analyze --json``;
- :class:`Gyro` -- the closed-loop gyro, advanced over a whole input series in Rust;
- :mod:`eigengyro.population` -- Monte-Carlo yield studies, device by device, with the
  table and summary the CLI writes; :mod:`eigengyro.dask` spreads them over a
  ``dask.distributed`` cluster.

Parameters are given by the names of the FMU's variable table (``split_ppm``,
``quality_factor``, ``alpha_resolution``, ...); Booleans as ``bool``, enumerations by item
name (``fidelity="carrier"``). Errors are :class:`EigenGyroError` subclasses carrying the
Rust error's message.
"""

from __future__ import annotations

from typing import Dict, Mapping, Optional, Union

import numpy as np

from ._eigengyro import (
    EigenGyroError,
    ModelError,
    ParameterError,
    SpecError,
    TableError,
)
from . import _eigengyro
from . import population

__all__ = [
    "analyze",
    "Gyro",
    "population",
    "EigenGyroError",
    "ParameterError",
    "ModelError",
    "SpecError",
    "TableError",
]

Value = Union[float, int, bool, str]


def analyze(params: Optional[Mapping[str, Value]] = None) -> Dict[str, object]:
    """The device figures of ``eigengyro analyze --json`` for ``params``.

    Keys and values are the CLI's (``eigenfrequencies_hz`` is a two-element list, every
    other value a float), bit for bit. Raises :class:`ParameterError` for an unknown name
    or a value out of its domain, :class:`ModelError` when the analysis fails.
    """
    return _eigengyro.analyze(dict(params) if params is not None else None)


class Gyro:
    """The closed-loop gyro (device, drive PLL, tuning, demodulation, rate estimate).

    ``Gyro(params)`` initializes it at time 0 with the inputs' start values (``params`` may
    set any parameter or input start value by name, e.g. ``{"noise": True, "seed": 3}``).
    """

    def __init__(self, params: Optional[Mapping[str, Value]] = None) -> None:
        self._gyro = _eigengyro.Gyro(dict(params) if params is not None else None)

    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return self._gyro.time

    def run(self, rate: np.ndarray, step: float) -> Dict[str, np.ndarray]:
        """Advance one communication step of ``step`` seconds per sample of ``rate``.

        ``rate`` (rad/s) is held over each step; the loop runs in Rust without returning to
        Python between steps. Returns the outputs after each step as float64 arrays of the
        length of ``rate`` (the FMU's output names: ``rate_estimate``,
        ``quadrature_estimate``, ``i_drive``, ..., ``frequency_split``), ``pll_locked`` as a
        bool array and ``time``.
        """
        series = np.ascontiguousarray(rate, dtype=np.float64)
        if series.ndim != 1:
            raise ParameterError(f"rate must be one-dimensional, got shape {series.shape}")
        raw = self._gyro.run(series, float(step))
        out = {
            name: np.frombuffer(data, dtype="<f8").copy()
            for name, data in raw.items()
            if name != "pll_locked"
        }
        out["pll_locked"] = np.frombuffer(raw["pll_locked"], dtype=np.uint8).astype(bool)
        return out
