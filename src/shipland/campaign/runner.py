"""``run_campaign``: N landings with random disturbances, on local processes or a Dask cluster.

Row schema (one row per run, ``DIR/runs/part-*.parquet``):

- ``index`` (run index), ``seed_entropy`` (the master seed; run ``i``'s stream is
  ``SeedSequence(seed_entropy).spawn(N)[i]``), ``noise_seed`` (its ``simulation.seed``);
- the sampled parameters by dotted name, list fields by component
  (``disturbance.force_sin_amplitude_mps2.x``, ..., ``helicopter.mass_kg``);
- ``status`` (a :class:`~shipland.sim.result.RunStatus` value, or ``failed`` when ``simulate``
  raised), ``error`` (the exception text of a failed run, else null);
- every metric of ``metrics.json`` as a column, as
  :func:`shipland.analysis.catalog.flatten_metrics` makes them: records by dotted key
  (``contact.time_s``), 3-vectors by ``.x, .y, .z`` (``landing_point_10s_m.x``), the
  predictor's cycles as one nested column (``prediction.predictions``, a list of records); null
  where the metric is (no contact, a failed run). ``contact`` is a boolean: the gear met the
  deck.

Parts share one schema (types fixed by the first part, see
:data:`~shipland.campaign.store.KNOWN_TYPES`), so ``pyarrow.dataset.dataset(DIR / "runs")`` or
``pandas.read_parquet(DIR / "runs")`` read them; :meth:`CampaignStore.read_table` keeps one row
per index, the latest written (a failed run retried with ``retry_failed``). Each invocation
appends its timing to ``DIR/sessions.jsonl``.

Chunks: runs go to the workers in chunks of consecutive indices (:func:`auto_chunk_size`: about
four chunks per worker, at most 8 runs each), results come back as chunks finish and are written
in parts of ``batch_size`` rows (or every ``flush_s`` seconds). The tasks are drawn lazily (run
``i``'s sample is drawn when its chunk is about to be submitted, :func:`pending_tasks`,
:func:`chunked`) and the executors hold a few chunks per worker at a time, so the memory of a
campaign does not grow with its number of runs.

A campaign over a grid of cells (``cells=``, :mod:`shipland.campaign.cells`; the operating
envelope, :mod:`shipland.campaign.envelope`) is one campaign of ``runs x cells`` rows, one pool of
tasks: row ``index = run * cells + cell`` carries ``cell``, ``cell_run`` and the cell's tags, and
its draws come from the cell's seed key and the run's index within the cell.

A campaign holds its folder for its whole duration (:meth:`CampaignStore.lock`), and repairs it
before resuming (:meth:`CampaignStore.repair`: damaged parts moved aside, their runs run again).
"""

from __future__ import annotations

import itertools
import math
import sys
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pyarrow as pa

from shipland.campaign.cells import Cell, cell_columns, cell_task, cells_record
from shipland.campaign.executors import ChunkFn, Outcome, Task, default_workers, make_executor
from shipland.campaign.sampling import (
    SAMPLING_VERSION,
    VarySpec,
    parameter_columns,
    parse_vary,
    sample_run,
)
from shipland.campaign.store import MANIFEST_FORMAT, CampaignError, CampaignStore, config_digest
from shipland.config import ScenarioConfig, load_scenario
from shipland.config.schema import MAX_SEED

if TYPE_CHECKING:
    import pandas

FAILED = "failed"
MAX_CHUNK = 8
CHUNKS_PER_WORKER = 4


@dataclass
class CampaignResult:
    """A finished (or resumed) campaign.

    Attributes
    ----------
    out_dir : Path
        The campaign folder.
    table : pyarrow.Table
        Every run's row, sorted by ``index`` (schema in :mod:`shipland.campaign.runner`).
    summary : dict
        The content of ``summary.json``.
    manifest : dict
        The content of ``campaign.json``.
    figures : list of Path
        The figures written (empty with ``plots=False``).
    """

    out_dir: Path
    table: pa.Table
    summary: dict[str, Any]
    manifest: dict[str, Any]
    figures: list[Path] = field(default_factory=list)

    def to_pandas(self) -> pandas.DataFrame:
        """The rows as a pandas DataFrame, one per run, sorted by ``index``.

        Raises
        ------
        MissingExtraError
            pandas is not installed (``pip install "shipland[analysis]"``).
        """
        from shipland.metadata import require

        require("pandas", "analysis", "CampaignResult.to_pandas")
        return self.table.to_pandas()

    @property
    def units(self) -> dict[str, str]:
        """The unit of each column that has one (the Parquet schema metadata)."""
        from shipland.analysis.catalog import column_unit

        return {name: unit for name in self.table.column_names if (unit := column_unit(name))}

    @classmethod
    def load(cls, directory: str | Path) -> CampaignResult:
        """Read a campaign folder: its rows (one per index, the latest written), manifest,
        ``summary.json`` (empty when the campaign has not finished) and figures.

        Raises
        ------
        CampaignError
            No such folder, no ``campaign.json``, or no rows yet.
        """
        import json

        from shipland.campaign.replay import read_manifest

        manifest = read_manifest(directory)
        store = CampaignStore(directory)
        table = store.read_table()
        if table is None:
            raise CampaignError(f"{store.root}: no rows in {store.runs_dir} yet")
        summary_path = store.root / "summary.json"
        try:
            summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
        except json.JSONDecodeError as exc:
            raise CampaignError(f"{summary_path}: not valid JSON ({exc})") from None
        figures = sorted(store.root.glob("*.png"))
        return cls(store.root, table, summary, manifest, figures)

    def replay(self, index: int):
        """Simulate run ``index`` again, exactly as the campaign did
        (:func:`shipland.campaign.replay.replay`); returns its :class:`SimResult`."""
        from shipland.campaign.replay import replay

        return replay(self.out_dir, index)


def _check_arguments(runs: int, master_seed: int, overrides: dict[str, Any]) -> None:
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise CampaignError(f"--runs: must be an integer >= 1 (got {runs!r})")
    if (isinstance(master_seed, bool) or not isinstance(master_seed, int)
            or not 0 <= master_seed <= MAX_SEED):
        raise CampaignError(f"--seed: the master seed must be an integer in [0, {MAX_SEED}] "
                            f"(it is stored in int64 columns; got {master_seed!r})")
    if "simulation.seed" in overrides:
        raise CampaignError("simulation.seed: each run draws its own noise seed from the master "
                            "seed; give the master seed with --seed MASTER (master_seed=)")


#: Fields that set how large a run is (steps, logged rows).
SIZE_FIELDS = ("simulation.dt_s", "simulation.duration_s", "simulation.log_period_s")
#: Standard deviations of a normal draw taken as its reach when a campaign is sized.
NORMAL_REACH = 6.0


def _reach(spec: VarySpec, value: Any) -> tuple[float, float]:
    """The smallest and the largest number ``spec`` can draw for a field whose scenario value
    is ``value`` (a normal one within :data:`NORMAL_REACH` standard deviations)."""
    if spec.form == "choice":
        numbers = [float(v) for v in spec.args
                   if isinstance(v, int | float) and not isinstance(v, bool)]
        return (min(numbers), max(numbers)) if numbers else (math.inf, -math.inf)
    a, b = spec.args
    if spec.form.endswith("normal"):
        a, b = a - NORMAL_REACH * b, a + NORMAL_REACH * b
    if spec.form.startswith("offset"):
        a, b = value + a, value + b
    elif spec.form.startswith("scale"):
        a, b = sorted((value * a, value * b))
    return a, b


def largest_run_bytes(base: ScenarioConfig, specs: Sequence[VarySpec]) -> tuple[int, str]:
    """The memory the largest run of a campaign can allocate for its log and noise samples
    (:func:`shipland.sim.simulate.run_memory_bytes`), with the ``--vary`` draws of the step,
    the duration and the log period at their extremes; and what sets it, in words.

    Raises
    ------
    CampaignError
        A ``--vary`` of ``simulation.dt_s`` that can draw a step of 0 or less.
    """
    from shipland.campaign.sampling import base_value
    from shipland.sim.simulate import run_memory_bytes

    sim = base.simulation
    dt, duration, log = sim.dt_s, sim.duration_s, sim.log_period_s
    why = []
    for spec in specs:
        if spec.key not in SIZE_FIELDS:
            continue
        low, high = _reach(spec, base_value(base, spec.key))
        if spec.key == "simulation.dt_s":
            if not low > 0.0:
                raise CampaignError(f"--vary {spec.text}: draws steps down to {low:g} s; a step "
                                    "must stay > 0 (give a distribution of positive steps, e.g. "
                                    "uniform(5e-4,2e-3))")
            dt = min(dt, low)
        elif spec.key == "simulation.duration_s":
            duration = max(duration, high)
        elif low > 0.0:
            log = low if log is None else min(log, low)
        why.append(spec.text)
    steps = max(1, int(round(duration / dt)))
    rows_every = max(1, int(math.floor(max(log or dt, dt) / dt + 1e-9)))
    text = (f"{steps} steps of {dt:g} s" + (f" (--vary {', '.join(why)})" if why else ""))
    return run_memory_bytes(steps, rows_every), text


def fit_workers(base: ScenarioConfig, specs: Sequence[VarySpec], workers: int | None,
                runs: int, available: int | None) -> int | None:
    """The local worker count that leaves every run room in memory: ``workers`` when that
    fits, fewer when ``workers`` was left to the default (one line on stderr says so).

    Raises
    ------
    CampaignError
        Not even one run fits, or the ``workers`` asked for do not (one line with the
        estimate and what to change).
    """
    from shipland.sim.simulate import MEMORY_SHARE

    need, what = largest_run_bytes(base, specs)
    if available is None:
        return workers
    room = MEMORY_SHARE * available
    asked = 1 if workers == 0 else (workers or default_workers())
    asked = max(1, min(asked, runs))

    def gib(n: float) -> str:
        return f"{n / 2**30:.3g} GiB"

    if need > room:
        raise CampaignError(
            f"simulation: a run of {what} needs {gib(need)} for its log and noise samples, more "
            f"than the {gib(room)} this machine can give; raise simulation.dt_s (or the lower "
            "bound of its --vary), shorten simulation.duration_s or raise "
            "simulation.log_period_s")
    if need * asked <= room:
        return workers
    fitting = int(room // need)
    if workers is not None and workers > 0:
        raise CampaignError(
            f"--workers {workers}: each run of {what} may need {gib(need)}, "
            f"{gib(need * asked)} for {asked} at once, more than the {gib(room)} this machine "
            f"can give; use --workers {fitting} or fewer")
    print(f"shipland: note: each run of {what} may need {gib(need)}; {fitting} of the "
          f"{asked} workers fit in the {gib(room)} this machine can give", file=sys.stderr)
    return fitting


def build_manifest(scenario: Any, base: ScenarioConfig, overrides: dict[str, Any],
                   vary: Sequence[VarySpec], master_seed: int, runs: int,
                   random_disturbance: bool,
                   cells: Sequence[Cell] | None = None) -> dict[str, Any]:
    """The ``campaign.json`` of a campaign; :data:`~shipland.campaign.store.IDENTITY_FIELDS`
    decide whether a folder holds the same campaign. Over ``cells``, ``runs`` is every row's
    count (runs per cell times cells) and ``cells`` the record of
    :func:`~shipland.campaign.cells.cells_record`."""
    from shipland.metadata import __version__, git_state

    config = base.model_dump(mode="json")
    commit, modified = git_state()
    return {
        "format": MANIFEST_FORMAT,
        "sampling_version": SAMPLING_VERSION,
        "scenario": base.name if isinstance(scenario, ScenarioConfig) else str(scenario),
        "config_sha256": config_digest(config),
        "vary": [spec.text for spec in vary],
        "master_seed": master_seed,
        "runs": runs * len(cells) if cells else runs,
        "random_disturbance": random_disturbance,
        **({"cells": cells_record(cells, runs)} if cells else {}),
        "overrides": {k: overrides[k] for k in sorted(overrides)},
        "shipland_version": __version__,
        "git_commit": commit,
        "git_tree_modified": modified,
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "config": config,
    }


def pending_tasks(indices: Iterable[int], master_seed: int, base: ScenarioConfig,
                  specs: Sequence[VarySpec], random_disturbance: bool,
                  cells: Sequence[Cell] | None = None) -> Iterator[Task]:
    """The tasks ``(i, overrides)`` of ``indices``, each sample drawn when it is asked for
    (:func:`~shipland.campaign.sampling.sample_run` depends on ``i`` only, so the order and the
    time of drawing change nothing); over ``cells``, each task's cell overrides and draws
    (:func:`~shipland.campaign.cells.cell_task`)."""
    bases: dict[int, ScenarioConfig] = {}
    for index in indices:
        if cells:
            yield index, cell_task(index, cells, master_seed, base, specs, random_disturbance,
                                   bases)
        else:
            yield index, sample_run(index, master_seed, base, specs,
                                    random_disturbance=random_disturbance)


def chunked(tasks: Iterable[Task], size: int) -> Iterator[list[Task]]:
    """Consecutive chunks of ``size`` tasks (the last may be shorter), drawn lazily."""
    iterator = iter(tasks)
    while chunk := list(itertools.islice(iterator, size)):
        yield chunk


def auto_chunk_size(n_tasks: int, workers: int) -> int:
    """Enough chunks to keep every worker busy to the end (``CHUNKS_PER_WORKER`` each), at
    most ``MAX_CHUNK`` runs per chunk so progress and interruption stay fine-grained."""
    return max(1, min(MAX_CHUNK, math.ceil(n_tasks / (max(workers, 1) * CHUNKS_PER_WORKER))))


def make_row(master_seed: int, overrides: dict[str, Any], outcome: Outcome,
             cells: Sequence[Cell] | None = None) -> dict[str, Any]:
    """The table row of one run (schema in this module's docstring); over ``cells``, the
    cell's columns follow ``index`` (:func:`~shipland.campaign.cells.cell_columns`)."""
    index, metrics, error = outcome
    row: dict[str, Any] = {"index": index, **(cell_columns(index, cells) if cells else {}),
                           "seed_entropy": master_seed, **parameter_columns(overrides)}
    if error is not None:
        row.update(status=FAILED, error=error, message=error.splitlines()[0])
    else:
        row.update(status=metrics["status"], error=None)
        row.update(metrics)
    return row


def _progress(total: int, initial: int, enabled: bool, name: str):
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, unit="run", desc=f"campaign {name}",
                disable=not enabled, smoothing=0.1, dynamic_ncols=True)


def _execute(store: CampaignStore, base: ScenarioConfig, tasks: Iterable[Task], n_tasks: int,
             master_seed: int, *, workers: int | None, scheduler: Any, chunk_size: int | None,
             batch_size: int, flush_s: float, progress: Any,
             chunk_fn: ChunkFn | None = None,
             cells: Sequence[Cell] | None = None) -> dict[str, Any]:
    """Run the ``n_tasks`` tasks of ``tasks`` and append their rows; returns this session's
    timing."""
    start = time.perf_counter()
    timing: dict[str, Any] = {"executor": "none", "workers": 0, "runs": 0, "wall_time_s": 0.0,
                              "startup_s": 0.0, "first_result_s": None, "interrupted": True}
    if n_tasks == 0:
        return {**timing, "interrupted": False}
    writer = store.writer(batch_size, flush_s)
    sent: dict[int, dict[str, Any]] = {}  # the overrides of the runs in flight, by index

    def draw(chunks: Iterable[list[Task]]) -> Iterator[list[Task]]:
        for chunk in chunks:
            sent.update(chunk)
            yield chunk

    if scheduler is None:  # compiled once here, the local workers load it from the cache
        from shipland.sim.simulate import warm_loop

        warm_loop(base)
    try:
        with make_executor(workers, scheduler, n_tasks, chunk_fn=chunk_fn,
                           config=base) as executor, writer:
            size = chunk_size or auto_chunk_size(n_tasks, executor.workers)
            timing.update(executor=executor.name, workers=executor.workers, chunk_size=size,
                          startup_s=time.perf_counter() - start)
            for outcomes in executor.run(base, draw(chunked(tasks, size))):
                if timing["first_result_s"] is None:
                    timing["first_result_s"] = time.perf_counter() - start
                writer.add([make_row(master_seed, sent.pop(o[0]), o, cells) for o in outcomes])
                progress.update(len(outcomes))
        timing["interrupted"] = False
    finally:  # the writer has flushed every row it was given, interrupted or not
        timing.update(runs=writer.written, wall_time_s=time.perf_counter() - start)
        store.append_session(timing)
    return timing


def run_campaign(
    scenario: str | Path | ScenarioConfig,
    runs: int,
    *,
    out_dir: str | Path,
    overrides: dict[str, Any] | None = None,
    vary: Sequence[str | VarySpec] = (),
    master_seed: int = 0,
    workers: int | None = None,
    scheduler: Any = None,
    resume: bool = False,
    retry_failed: bool = False,
    progress: bool = True,
    random_disturbance: bool = True,
    chunk_size: int | None = None,
    batch_size: int = 200,
    flush_s: float = 10.0,
    plots: bool = True,
    chunk_fn: ChunkFn | None = None,
    command: Sequence[str] | None = None,
    figure_options: Any = None,
    cells: Sequence[Cell] | None = None,
) -> CampaignResult:
    """Run a Monte Carlo campaign of ``runs`` landings and write its rows, summary and figures.

    Parameters
    ----------
    scenario : str, Path or ScenarioConfig
        ``"A"``, ``"B"``, a TOML file or a validated configuration.
    runs : int
        Number of runs N.
    out_dir : str or Path
        Campaign folder: ``campaign.json``, ``runs/part-*.parquet``, ``summary.json``, figures.
    overrides : dict, optional
        Dotted overrides applied to every run (as ``--set``); not ``simulation.seed``.
    vary : sequence of str or VarySpec
        ``KEY=DIST`` specifications (see :mod:`shipland.campaign.sampling`).
    master_seed : int
        Run ``i`` draws from ``SeedSequence(master_seed).spawn(runs)[i]``.
    workers : int, optional
        Local worker processes; ``None``: all cores; ``0``: in this process.
    scheduler : str or distributed.Client, optional
        Run on this Dask cluster instead of local processes.
    resume : bool
        Continue the campaign in ``out_dir``: run only the indices without a row. Damaged parts
        and lines of ``sessions.jsonl`` are moved into ``out_dir/damaged/`` first (one line on
        stderr each), and the runs of those parts run again. With more ``runs`` than the
        folder's campaign (more a cell over ``cells``) and all else the same, the campaign
        grows by the new runs. A campaign begun before fields were added to the configuration
        is the same campaign when those fields hold their defaults (one line on stderr names
        them).
    retry_failed : bool
        With ``resume``, also run again the runs whose row has status ``failed``; the new row
        supersedes the old one (the table keeps the latest row of each index).
    progress : bool
        Show a progress bar (tqdm, on stderr).
    random_disturbance : bool
        Draw the disturbances of Section V.B per run (default); ``False`` keeps the scenario's.
    chunk_size : int, optional
        Runs per task sent to a worker; default: see :func:`auto_chunk_size`.
    batch_size : int
        Rows per Parquet part.
    flush_s : float
        Also write a part when this many seconds have passed since the last one.
    plots : bool
        Write the figures.
    chunk_fn : callable, optional
        What the workers run on a chunk of tasks, default
        :func:`~shipland.campaign.executors.run_chunk`: the hook for fault tests (a module-level
        function that kills its worker on a chosen run and calls ``run_chunk`` otherwise).
    command : sequence of str, optional
        The command line that asked for the campaign (after ``shipland``), recorded in the
        ``provenance`` of ``summary.json``.
    figure_options : FigureOptions, optional
        Formats, dpi and style of the figures (:class:`shipland.analysis.plots.FigureOptions`).
    cells : sequence of Cell, optional
        A campaign over these cells (:mod:`shipland.campaign.cells`): ``runs`` runs in each,
        ``runs x len(cells)`` rows in one pool of tasks, run-major (every cell's first run
        before any cell's second).

    Returns
    -------
    CampaignResult

    Raises
    ------
    ConfigError
        Bad scenario, override or ``--vary``; a folder holding another campaign, or in use by
        another process (:class:`CampaignError`); a worker that died at start-up (one line).
    """
    from shipland.campaign.store import write_json
    from shipland.campaign.summary import summarize, write_figures
    from shipland.metadata import provenance

    overrides = dict(overrides or {})
    _check_arguments(runs, master_seed, overrides)
    base = load_scenario(scenario, overrides)
    if base.simulation.controller is not None:  # a wrong controller is named before any run
        from shipland.control.interface import load_controller

        load_controller(base.simulation.controller)
    cells = list(cells or [])
    for cell in cells:  # a cell the schema rejects is named before any run
        if "simulation.seed" in cell.overrides:
            raise CampaignError("simulation.seed: a cell cannot fix the noise seed; each run "
                                "draws its own")
        cell_config = load_scenario(base, cell.overrides)
        if cell_config.simulation.controller is not None:
            from shipland.control.interface import load_controller

            load_controller(cell_config.simulation.controller)
    total = runs * len(cells) if cells else runs
    specs = [v if isinstance(v, VarySpec) else parse_vary(v, base) for v in vary]
    if scheduler is None:  # a cluster's memory is its own: each run checks its size there
        from shipland.sim.simulate import available_memory_bytes

        workers = fit_workers(base, specs, workers, total, available_memory_bytes())
    manifest = build_manifest(scenario, base, overrides, specs, master_seed, runs,
                              random_disturbance, cells)
    store = CampaignStore(out_dir)
    with store.lock():
        store.prepare(manifest, resume)
        store.repair()
        manifest = store.read_manifest()
        status = store.latest_status()
        skip = {i for i, st in status.items() if not (retry_failed and st == FAILED)}
        skip.intersection_update(range(total))
        indices = (i for i in range(total) if i not in skip)
        tasks = pending_tasks(indices, master_seed, base, specs, random_disturbance, cells)
        n_tasks = total - len(skip)
        with _progress(total, total - n_tasks, progress, base.name) as bar:
            timing = _execute(store, base, tasks, n_tasks, master_seed, workers=workers,
                              scheduler=scheduler, chunk_size=chunk_size, batch_size=batch_size,
                              flush_s=flush_s, progress=bar, chunk_fn=chunk_fn, cells=cells)
        table = store.read_table()
        summary = summarize(table, manifest, timing, store.read_sessions(),
                            target_half_side_m=base.target.half_side_m)
        summary["provenance"] = provenance(seed=master_seed, config=manifest["config"],
                                           command=command)
        write_json(store.root / "summary.json", summary)
        figures = (write_figures(table, store.root, base.target.half_side_m, figure_options)
                   if plots else [])
    return CampaignResult(store.root, table, summary, manifest, figures)
