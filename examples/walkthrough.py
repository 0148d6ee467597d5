# %% [markdown]
# # shipland in ten minutes: one landing, a comparison, a small campaign
#
# A script in jupytext's percent format: run it as it is (`python examples/walkthrough.py`), or
# open it as a notebook (`jupytext --to notebook examples/walkthrough.py`). The tests run it with
# `SHIPLAND_WALKTHROUGH_SMALL=1`, which shortens the runs.

# %%
import os
import tempfile
from pathlib import Path

import shipland
from shipland.campaign.runner import run_campaign

SMALL = os.environ.get("SHIPLAND_WALKTHROUGH_SMALL") == "1"
DURATION_S = 12.0 if SMALL else 20.0
RUNS = 4 if SMALL else 50
out = Path(tempfile.mkdtemp(prefix="shipland-walkthrough-"))
print("shipland", shipland.__version__, "writing to", out)

# %% [markdown]
# ## 1. One landing of Scenario A with the paper's design
# `t0 = 95 s` is the switching time of the paper's figures; without it the ship-motion predictor
# chooses the landing window.

# %%
paper = shipland.simulate("A", overrides={"simulation.t0_s": 95.0,
                                          "simulation.duration_s": DURATION_S})
print(paper.status, "-", paper.message)
print("smallest barrier h:", paper.metrics["min_h_m2"], "m^2")

# %% [markdown]
# ## 2. The same landing with the improved profile, side by side

# %%
improved = shipland.simulate("A", overrides={"simulation.t0_s": 95.0,
                                             "simulation.duration_s": DURATION_S,
                                             "simulation.profile": "improved"})
for name, result in (("paper", paper), ("improved", improved)):
    contact = result.metrics["contact"]
    where = (f"{100 * contact['position_error_m']:.1f} cm off centre at "
             f"{abs(contact['vertical_speed_mps']):.2f} m/s" if contact else "no contact")
    print(f"{name:9s} {result.status:12s} {where}")
figure = improved.plot("image_plane")  # any of shipland.analysis.plots.FIGURES by name
figure.savefig(out / "improved_image_plane.png")

# %% [markdown]
# ## 3. A small Monte Carlo campaign with the paper's random disturbances

# %%
campaign = run_campaign("A", RUNS, out_dir=out / "campaign", master_seed=101, workers=0,
                        overrides={"simulation.t0_s": 95.0, "simulation.profile": "improved",
                                   "simulation.duration_s": DURATION_S}, progress=False)
summary = campaign.summary
print(f"{summary['touchdown_goals']['count']} of {summary['rows']} runs met the touchdown goals;"
      f" thrust margin p50 {summary['thrust_margin']['statistics']['p50']:.3f}")
