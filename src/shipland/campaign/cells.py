"""Campaigns over a grid of cells: the runs of every cell are one pool of tasks.

A cell is a set of overrides applied to its runs (the wind over the deck of an operating
envelope, :mod:`shipland.campaign.envelope`), a seed key and the columns that tag its rows. A
campaign with ``C`` cells and ``R`` runs per cell has ``R x C`` rows; run ``r`` of cell ``c`` is the
campaign's index ``r * C + c`` (run-major: the pool goes through every cell's first run before
any cell's second, so an interrupted campaign has runs in every cell) and draws everything from
``default_rng(SeedSequence(master_seed, spawn_key=(*seed_key, r)))``
(:func:`shipland.campaign.sampling.run_generator`). A cell's seed key comes from its
coordinates (:func:`seed_key` of a canonical text of them), not from its place in the grid, so
its runs are the same on any executor and in any grid that holds that cell.

The manifest ``campaign.json`` keeps the cells (:func:`cells_record`); they are part of the
campaign's identity, so ``--resume`` refuses a folder of another grid.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from shipland.campaign.sampling import VarySpec
    from shipland.config import ScenarioConfig

#: Prefix of the text a cell's seed key is a digest of (a new one would change every draw).
SEED_KEY_VERSION = "shipland-cell-1"


@dataclass(frozen=True)
class Cell:
    """One cell of a campaign over a grid.

    Attributes
    ----------
    overrides : dict
        Dotted overrides of the cell's runs (applied after the campaign's own, before each
        run's draws); not ``simulation.seed``.
    seed_key : tuple of int
        The cell's part of every run's spawn key (:func:`seed_key`), each in ``[0, 2**32)``.
    tags : dict
        Columns of the cell's rows (its coordinates by name, e.g. ``wind_speed_kn``), after
        ``cell`` and ``cell_run``.
    """

    overrides: dict[str, Any]
    seed_key: tuple[int, ...]
    tags: dict[str, Any] = field(default_factory=dict)


def seed_key(text: str) -> tuple[int, int]:
    """The seed key of a cell whose coordinates read ``text``: the first 8 bytes of the
    SHA-256 of ``"shipland-cell-1:" + text``, as two 32-bit words.

    Parameters
    ----------
    text : str
        A canonical text of the cell's coordinates, e.g.
        ``"wind_speed_kn=15|from_deg=-30"``.

    Returns
    -------
    tuple of int
        Two integers in ``[0, 2**32)``.
    """
    digest = hashlib.sha256(f"{SEED_KEY_VERSION}:{text}".encode()).digest()
    return (int.from_bytes(digest[:4], "big"), int.from_bytes(digest[4:8], "big"))


def cell_and_run(index: int, n_cells: int) -> tuple[int, int]:
    """``(cell, run)`` of the campaign index ``index`` among ``n_cells`` cells (run-major:
    ``index = run * n_cells + cell``)."""
    return index % n_cells, index // n_cells


def cells_record(cells: Sequence[Cell], runs_per_cell: int) -> dict[str, Any]:
    """The manifest's record of the cells: ``{"runs_per_cell": R, "index": "run * cells +
    cell", "cells": [{"overrides", "seed_key", "tags"}, ...]}``, in JSON's own types (so a
    record read back from ``campaign.json`` compares equal)."""
    return {
        "runs_per_cell": int(runs_per_cell),
        "index": "run * cells + cell",
        "cells": [{"overrides": {k: _plain(v) for k, v in c.overrides.items()},
                   "seed_key": [int(k) for k in c.seed_key],
                   "tags": {k: _plain(v) for k, v in c.tags.items()}} for c in cells],
    }


def cells_from_record(record: Mapping[str, Any]) -> list[Cell]:
    """The cells of a manifest's record (:func:`cells_record`)."""
    return [Cell(dict(c["overrides"]), tuple(int(k) for k in c["seed_key"]), dict(c["tags"]))
            for c in record["cells"]]


def cell_task(index: int, cells: Sequence[Cell], master_seed: int, base: ScenarioConfig,
              specs: Sequence[VarySpec], random_disturbance: bool,
              bases: dict[int, ScenarioConfig] | None = None) -> dict[str, Any]:
    """The overrides of the campaign's run ``index`` in a campaign over ``cells``: its cell's
    overrides, then the draws of run ``r`` of that cell
    (:func:`~shipland.campaign.sampling.sample_run` with the cell's seed key). The ``--vary``
    draws that move a field from its value (``offset_*``, ``scale_*``) start from the cell's
    value: the cell's configuration is validated once (kept in ``bases`` by cell) when there
    are ``specs``.

    Raises
    ------
    ConfigError
        A cell's overrides that the schema rejects (one line naming the field).
    """
    from shipland.campaign.sampling import sample_run
    from shipland.config import load_scenario

    c, r = cell_and_run(index, len(cells))
    cell = cells[c]
    cell_base = base
    if specs:
        bases = {} if bases is None else bases
        if c not in bases:
            bases[c] = load_scenario(base, cell.overrides)
        cell_base = bases[c]
    drawn = sample_run(r, master_seed, cell_base, specs, random_disturbance=random_disturbance,
                       cell_key=cell.seed_key)
    return {**cell.overrides, **drawn}


def cell_columns(index: int, cells: Sequence[Cell]) -> dict[str, Any]:
    """The columns that tag the row of the campaign's run ``index``: ``cell``, ``cell_run``
    and the cell's :attr:`Cell.tags`."""
    c, r = cell_and_run(index, len(cells))
    return {"cell": c, "cell_run": r, **cells[c].tags}


def _plain(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value
