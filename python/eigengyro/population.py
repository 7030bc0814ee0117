"""Population studies from Python: the CLI's per-device pipeline, table and summary.

``spec`` is the TOML text of a population spec (see ``eigengyro population --help`` and the
README) or a :class:`os.PathLike` naming a spec file. Device ``i`` depends on the spec and
``(seed, i)`` alone, so any list of indices can be computed anywhere, in any order, and
reassembled into exactly the table ``eigengyro population`` writes.
"""

from __future__ import annotations

import json
import os
from typing import Dict, Iterable, List, Sequence, Union

from . import _eigengyro

__all__ = ["run", "rows", "table", "summary", "devices", "spec_text"]

SpecLike = Union[str, "os.PathLike[str]"]


def spec_text(spec: SpecLike) -> str:
    """The TOML text of ``spec`` (a path is read; a ``str`` is the text itself)."""
    if isinstance(spec, os.PathLike):
        with open(spec, encoding="utf-8") as f:
            return f.read()
    return spec


def run(spec: SpecLike, indices: Iterable[int]) -> List[Dict[str, object]]:
    """Evaluate the devices ``indices`` of ``spec``.

    Each device is a dict: ``index``, ``parameters`` (``{name: drawn value}``), ``figures``
    (``{figure: value}``, the CLI's numbers bit for bit; empty for a failed device),
    ``passed`` (``{criterion: bool}``), ``pass`` and ``failure`` (the reason, or ``None``).
    Raises :class:`eigengyro.SpecError` for a spec that does not parse.
    """
    return _eigengyro.population_run(spec_text(spec), [int(i) for i in indices])


def rows(spec: SpecLike, indices: Iterable[int]) -> List[str]:
    """The ``devices.csv`` lines (each with its line break) of the devices ``indices``."""
    return _eigengyro.population_rows(spec_text(spec), [int(i) for i in indices])


def devices(spec: SpecLike) -> int:
    """The spec's device count."""
    return _eigengyro.population_devices(spec_text(spec))


def table(spec: SpecLike, lines: Iterable[str]) -> str:
    """``devices.csv``: the header and ``lines`` (from :func:`rows`) in index order."""
    text = spec_text(spec)
    ordered: Sequence[str] = sorted(lines, key=lambda line: int(line.split(",", 1)[0]))
    return _eigengyro.population_header(text) + "".join(ordered)


def summary(spec: SpecLike, devices_csv: str, wall_seconds: float, threads: int) -> str:
    """``summary.json`` (text) of a complete table, as the CLI writes it; ``wall_seconds``
    and ``threads`` describe how it was computed (``devices_per_second`` follows)."""
    return _eigengyro.population_summary(
        spec_text(spec), devices_csv, float(wall_seconds), int(threads)
    )


def summary_dict(spec: SpecLike, devices_csv: str, wall_seconds: float, threads: int) -> Dict[str, object]:
    """:func:`summary` parsed."""
    return json.loads(summary(spec, devices_csv, wall_seconds, threads))
