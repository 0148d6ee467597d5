"""SHA-256 digests of every logged signal of reference runs: the bit-for-bit regression guard.

``python tests/signal_digests.py --write`` records the digests of the current code in
``tests/data/signal_digests.json``; ``tests/test_signal_digests.py`` checks them. Record them
again only for a change that is meant to alter the numbers, and say so in its commit.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

DIGEST_PATH = Path(__file__).parent / "data" / "signal_digests.json"

#: name -> (scenario, overrides): the paper profile on A and B at the paper's t0, the improved
#: profile on both, the improved profile with a body-fixed camera, the literal freeze rule of
#: (30) (the integrator's re-evaluations), and a 30 Hz camera with 50 ms of latency compensated.
REFERENCE_RUNS: dict[str, tuple[str, dict]] = {
    "paper-A-t95": ("A", {"simulation.t0_s": 95.0}),
    "paper-B-t130": ("B", {"simulation.t0_s": 130.0}),
    "improved-A-t95": ("A", {"simulation.t0_s": 95.0, "simulation.profile": "improved"}),
    "improved-B-t130": ("B", {"simulation.t0_s": 130.0, "simulation.profile": "improved"}),
    "improved-strapdown-A-t95": ("A", {"simulation.t0_s": 95.0, "simulation.profile": "improved",
                                       "camera.model": "strapdown"}),
    "paper-freeze-A-t95": ("A", {"simulation.t0_s": 95.0,
                                 "controller.estimator.freeze_rule": True}),
    "improved-latency-A-t95": ("A", {"simulation.t0_s": 95.0, "simulation.profile": "improved",
                                     "camera.frame_rate_hz": 30.0, "camera.latency_s": 0.05}),
}


def signal_digest(values: np.ndarray) -> str:
    """SHA-256 of a signal's shape and its float64 bytes in C order."""
    array = np.ascontiguousarray(values, dtype=np.float64)
    digest = hashlib.sha256(repr(array.shape).encode())
    digest.update(array.tobytes())
    return digest.hexdigest()


def run_digests(scenario: str, overrides: dict) -> dict[str, str]:
    """Digest of every logged signal of one run, by signal name."""
    from shipland.sim.simulate import simulate

    result = simulate(scenario, overrides=overrides)
    return {name: signal_digest(values) for name, values in sorted(result.signals.items())}


def main(argv: list[str]) -> int:
    digests = {name: run_digests(*run) for name, run in REFERENCE_RUNS.items()}
    if "--write" in argv:
        DIGEST_PATH.write_text(json.dumps(digests, indent=1, sort_keys=True) + "\n")
        print(f"wrote {DIGEST_PATH}")
    else:
        print(json.dumps(digests, indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
