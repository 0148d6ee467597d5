"""Run one row of a campaign again, exactly: ``shipland replay CAMPAIGN INDEX``.

A run's result depends only on the campaign's configuration and the run's own draws (its noise
seed, disturbances and ``--vary`` samples), and those depend only on the master seed and the run
index (:func:`~shipland.campaign.sampling.sample_run`). The manifest ``campaign.json`` keeps the
resolved configuration, the ``--vary`` specifications, the master seed and whether the
disturbances were drawn, so the run is made again from the folder alone, as the campaign's
worker made it (:func:`~shipland.campaign.executors.run_one`), with every signal logged: the
outlier that a summary shows can be looked at.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from shipland.campaign.sampling import SAMPLING_VERSION, parse_vary, sample_run
from shipland.campaign.store import CampaignError, CampaignStore
from shipland.config.loader import validate_scenario


def read_manifest(campaign_dir: str | Path) -> dict[str, Any]:
    """The manifest of the campaign in ``campaign_dir``.

    Raises
    ------
    CampaignError
        No such folder, or no ``campaign.json`` in it.
    """
    store = CampaignStore(campaign_dir)
    if not store.root.is_dir():
        raise CampaignError(f"{store.root}: no such folder (give a campaign folder, e.g. "
                            "results/campaign-A)")
    manifest = store.read_manifest()
    if manifest is None:
        raise CampaignError(f"{store.root}: no {store.manifest_path.name} (not a shipland "
                            "campaign folder)")
    return manifest


def replay_overrides(manifest: dict[str, Any], index: int) -> tuple[Any, dict[str, Any]]:
    """The base configuration of a campaign and the overrides of its run ``index``.

    Parameters
    ----------
    manifest : dict
        ``campaign.json``.
    index : int
        Run index, ``0 <= index < runs``.

    Returns
    -------
    (ScenarioConfig, dict)
        What the campaign's worker simulated: ``simulate(base, overrides=overrides)``.

    Raises
    ------
    CampaignError
        An index out of range, or a manifest this shipland cannot draw the same samples for.
    """
    runs = manifest.get("runs")
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < (runs or 0):
        raise CampaignError(f"INDEX: the campaign has runs 0 to {(runs or 0) - 1} "
                            f"(got {index!r})")
    version = manifest.get("sampling_version")
    if version != SAMPLING_VERSION:
        raise CampaignError(f"campaign.json: drawn with sampling version {version!r}; this "
                            f"shipland draws with version {SAMPLING_VERSION}, so it cannot "
                            "make the same run again")
    base = validate_scenario(manifest["config"])
    specs = [parse_vary(text, base) for text in manifest.get("vary", [])]
    overrides = sample_run(index, manifest["master_seed"], base, specs,
                           random_disturbance=manifest.get("random_disturbance", True))
    return base, overrides


def replay(campaign_dir: str | Path, index: int):
    """Simulate run ``index`` of the campaign in ``campaign_dir`` again, as its worker did.

    A manifest written by another shipland version is replayed with a note on stderr: the
    draws are the same, the simulation may not be.

    Returns
    -------
    SimResult
        Its metrics equal the campaign row's (all but ``wall_time_s``), its signals are the
        run's, logged. Where the predictor chose t0, ``prediction`` is its full search (both
        fits in every cycle, for the figures and ``prediction.json``), which chooses the same
        t0; ``metrics["prediction"]`` is the campaign's, decision-only, record.
    """
    from shipland.config import load_scenario
    from shipland.metadata import __version__
    from shipland.sim.simulate import resolve_t0, simulate

    manifest = read_manifest(campaign_dir)
    base, overrides = replay_overrides(manifest, index)
    made_by = manifest.get("shipland_version")
    if made_by is not None and made_by != __version__:
        print(f"shipland: note: the campaign was run by shipland {made_by}, this is "
              f"{__version__}; the draws are the same, the results may differ",
              file=sys.stderr)
    result = simulate(base, overrides=overrides, full_prediction=False)
    if result.prediction is not None:
        _, _, full = resolve_t0(load_scenario(base, overrides), full_prediction=True)
        if full is not None and full.t0_s == result.prediction.t0_s:
            result.prediction = full
    return result
