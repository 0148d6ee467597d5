"""Monte Carlo campaigns: thousands of landings with random disturbances (Section V.B, Fig. 18),
on local processes by default or on a Dask distributed cluster.

>>> from shipland.campaign import run_campaign
>>> result = run_campaign("A", 100, out_dir="results/campaign-A",
...                       overrides={"simulation.t0_s": 95.0})  # doctest: +SKIP
>>> result.summary["inside_square"]["fraction"]  # doctest: +SKIP
"""

from shipland.campaign.runner import CampaignResult, run_campaign
from shipland.campaign.sampling import VarySpec, parse_vary, run_generator, sample_run
from shipland.campaign.store import CampaignError, CampaignStore

__all__ = [
    "CampaignError",
    "CampaignResult",
    "CampaignStore",
    "VarySpec",
    "parse_vary",
    "run_campaign",
    "run_generator",
    "sample_run",
]
