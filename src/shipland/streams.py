"""The random streams of one run: independent generators drawn from its seed.

Stream ``i`` is the ``i``-th child of ``SeedSequence(seed)`` (spawn key ``(i,)``), so a stream
added at the end of :data:`STREAMS` leaves every earlier one unchanged, bit for bit.
"""

from __future__ import annotations

import numpy as np

#: The streams in the order of their children: the feature, attitude and ship-sensor noise
#: (``shipland.sim.noise``), the sea (``shipland.ship.deck``), the wind turbulence
#: (``shipland.wind.field``), the rendered camera's pixel noise
#: (``shipland.perception.perception``), the predictor's frames
#: (``shipland.perception.deck_attitude``) and the deck sensor of the recovery manager's
#: forecasts (``shipland.prediction.forecaster``).
STREAMS = ("feature", "attitude", "ship", "sea", "wind", "vision", "image_attitude",
           "deck_sensor")


def run_stream(seed: int, name: str) -> np.random.Generator:
    """The generator of the stream ``name`` (one of :data:`STREAMS`) of the run with ``seed``."""
    index = STREAMS.index(name)
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(index + 1)[index])
