"""Controller profiles: named presets applied under the scenario file and the overrides.

``paper`` is the schema's defaults: the design as published. ``improved`` changes only what is
listed here; each entry is an ordinary config field, so any of them can be switched back to
show its effect (the ablation table of docs/profiles.md does exactly that).
"""

from __future__ import annotations

from typing import Any

from shipland.config.dotted import has

PROFILES: dict[str, dict[str, Any]] = {
    "paper": {},
    "improved": {
        # command filter (49) fast and damped, so X2 is a real feed-forward of Q_c_dot
        "controller.attitude.filter_damping": 0.7,
        "controller.attitude.filter_frequency_radps": 25.0,
        # Chebyshev inputs of order one instead of metres (T3(3.9) = 225 saturates D_hat), and a
        # slower, nearly leak-free update: sigma chi = 2.8 1/s pulled D_hat to about 0.7 D
        "controller.estimator.zeta1_scale_m": 5.0,
        "controller.estimator.zeta2_scale_m": 0.1,
        "controller.estimator.bounded_inputs": True,
        # B's lumped D reaches 1.4 m/s^2: a bound of 2 still keeps k_alpha + k_beta + Theta < g
        "controller.estimator.theta_d": [2.0, 2.0, 2.0],
        # D_hat follows D at about chi |Phi|^2 / (k_gamma - alpha) rad/s (|Phi|^2 ~ 3 near the
        # target), while its feature noise grows with chi |Phi|^2 alone: a lower k_gamma buys
        # bandwidth without noise, so chi can come down (Theorem 1 needs k_gamma - alpha > 1/2)
        "controller.estimator.chi": 20.0,
        "controller.estimator.sigma": 0.005,
        "controller.translational.k_gamma": 40.0,
        # a stiffer position loop (Theorem 1 still holds: sqrt(k_beta k_m) <= k_alpha <=
        # (k_beta + k_m) / 2 and k_alpha + k_beta + Theta_D3 < g)
        "controller.translational.k_m": 4.0,
        "controller.translational.k_alpha": 3.0,
        # zeta1 takes the filter's and the limits' correction, so D_hat does not wind up while
        # the thrust limit holds the command back
        "controller.translational.command_compensation": True,
        # features low-passed before the controller and the observer
        "camera.feature_filter_time_constant_s": 0.012,
        "camera.latency_compensation": True,
        # observer: faster, fed the thrust along the measured body axis, and with the feature
        # low-pass in its model (reading the low-passed features as q lags V_a_hat by about
        # tau times the acceleration); lambda1 = 50 puts its poles at -50 +- 1j and -1/tau
        # (lambda2 is then unused)
        "controller.observer.lambda1": 50.0,
        "controller.observer.lambda2": 25.0,
        "controller.observer.measured_thrust_direction": True,
        "controller.observer.models_feature_filter": True,
        # barrier kept inside iota minus a margin for the estimation and attitude errors
        "controller.safety.margin_m": 0.5e-3,
        # the passed-on command respects thrust and tilt limits: a QP with a barrier row per
        # point (slack only when they cannot all hold) and the limits as hard polyhedral rows
        "controller.limits.limit_command": True,
        "controller.safety.rows": "every_point",
        # descend only while aligned, then touch down and stop
        "controller.descent.enabled": True,
        "controller.descent.gate_slope": 1.0,
        "controller.descent.gate_min_m": 0.03,
        # the set-point's own acceleration as feed-forward: D_hat z then tracks D, not q_d_ddot
        "controller.descent.feed_forward": True,
        "simulation.stop_at_contact": True,
    },
}


#: The seeds the improved profile's gains were tuned on: campaign master seeds and the per-run
#: seeds of single runs (``simulation.seed``). The campaign goal tests check the profile on master
#: seeds that are not among these (held out); the fixed-seed tests of single runs use the tuning
#: seeds and say so.
TUNING_MASTER_SEEDS: tuple[int, ...] = (0, 2, 3, 5, 2027)  # 2, 3: the body-fixed preset;
# 3, 5, 2027: the recovery manager's rule and wave-off settings
TUNING_RUN_SEEDS: tuple[int, ...] = (0, 1)
#: Master seeds never used for tuning, on which the campaign goals are checked.
HELD_OUT_MASTER_SEEDS: tuple[int, ...] = (7, 11, 101, 4242)  # 101: the body-fixed checks;
# 4242: the recovery manager's campaigns after its wave-off settings

# Extra presets of a profile for one camera model. A body-fixed camera turns with the body, so its
# image moves by about lambda tan(tilt) when the helicopter tilts (2.2 mm at 35 deg, against a
# 7 mm field of view): the improved profile keeps the tilt within 20 deg (1.2 mm) there, which
# keeps h_c >= 0 in both scenarios where 35 deg does not (docs/results.md, "The body-fixed camera").
#
# The QP with a row per point does worse there: at the start and while the body turns, the
# attitude motion drives h_c_ddot of every point, points deep inside the view included, and
# their rows cannot all hold within the thrust and tilt rows (slacks up to 180 m/s^2); h_c < 0
# for 0.56 s in A and 0.70 s in B with a slack per row (0.60 s in A with one shared slack).
# The worst point's row alone, with the exact limits after it, kept h_c >= 0 in A and B with
# the scenario's disturbances, but not with the campaign's random ones (issue #15: h_c >= 0 in
# 79/100 runs of A on master seed 11, 11 runs diverged): those rows take Omega_dot from the model
# with the previous step's torque, which the previous filtered command set, and the filter and
# the limits chatter step by step (U_con flips between 20 deg of tilt and none, torque demand
# 40-180 N m); near the deck the translational row asks for accelerations whose tilt turns the
# view off the target. The rows at the commanded attitude (safety.rows = "commanded_attitude",
# vision/strapdown.py (C1)-(C3)) constrain the image the camera will see once the body has
# turned to R_c(U), with the thrust and tilt limits as hard rows of the same QP; 2 deg of view
# and 0.1 s of preview cover the attitude loop's lag (tuned on master seeds 0, 2 and 3).
#
# Near the deck the target fills most of the view (corners 5.8-6.2 mm of 7 at 0.1-0.12 m), so
# the rows leave a few degrees of tilt, less than B's lumped disturbance of up to 1.4 m/s^2 asks
# for: while the gate holds the descent for 3 cm of alignment, the helicopter drifts and the view
# is lost (3/200 runs of B on seed 2). A gate of 4 cm at the deck (the goal is 5 cm) lets it
# touch down instead of hovering there.
CAMERA_PRESETS: dict[tuple[str, str], dict[str, Any]] = {
    ("improved", "strapdown"): {"controller.limits.max_tilt_deg": 20.0,
                                "controller.safety.rows": "commanded_attitude",
                                "controller.safety.angle_margin_deg": 2.0,
                                "controller.descent.gate_min_m": 0.04,
                                "controller.safety.preview_s": 0.1,
                                # the deck case (issue #15): the rows, linearised at U, are
                                # normal to U, so where the filter turns U by phi it also
                                # lengthens it by 1 / cos(phi): at the deck 1.9 m/s^2 more
                                # thrust lifted the gear off, the helicopter drifted and the
                                # view was lost. U_con at the length closest to U (the rows
                                # see only its direction), and a descent that goes on once the
                                # set-point is within 3 cm of the deck, where a closing gate
                                # held the gear 2-10 mm above it while it drifted. Tuned on
                                # master seeds 0, 2 and 3: rectangle B seed 2 197/200 ->
                                # 200/200 (198/200 with nominal_length alone, 199/200 with a
                                # 2 cm commit), B seed 3 and A seed 0 200/200; circle B seed 2
                                # 199/200 -> 200/200, B seed 3 and A seed 0 200/200
                                "controller.safety.nominal_length": True,
                                "controller.descent.commit_height_m": 0.03,
                                # the torque demand within the plant's 20 N m: in the first
                                # 0.1 s D_hat and U swing and Q_c turns at up to 2 rad/s, and
                                # the feed-forward J R_e Omega_c_dot of (52) asked for up to
                                # 60 N m; the command filter (49) with X2_dot within 20 1/s^2,
                                # tracked as X1, keeps it within 15.4 N m (master seed 0)
                                "controller.attitude.track_filtered_command": True,
                                "controller.attitude.filter_acceleration_limit": 20.0,
                                # a rectangular sensor yawed with the target's edges below
                                # q_z = 0.5 m (from zero at 1 m): the deck's yaw otherwise
                                # turns the square's diagonal onto the short side (B, seed 2:
                                # h_c >= 0 in 179/200 runs, 197/200 aligned; aligned from the
                                # start, A lost 14/200, its line of sight on the short side);
                                # no effect with the circle
                                "controller.attitude.yaw_command": "align_sensor",
                                # the estimator learns faster (chi of (30); 20 in the
                                # profile): at 30 Hz with 30 ms of latency the derotated,
                                # late features let D_hat lag B's lateral disturbance near
                                # the deck, and the gear drifted 5-6 cm off (B seed 2: 194/200
                                # within the goals at chi 20, 197 at 25, 200 at 30 and 35,
                                # 199 at 40, 182 at 45, 137 at 50, 63 at 60: keep well below
                                # that edge); at every step A seed 0 and B seeds 2 and 3
                                # stay 200/200, with the rectangle too (B seed 2)
                                "controller.estimator.chi": 30.0,
                                # the body-fixed camera lands better on the late frames as they
                                # are (A at 50 ms: 1.7 cm at 11.6 s, against 2.5 m at 17.6 s
                                # compensated; docs/results.md)
                                "camera.latency_compensation": False},
}


def preset_for(profile: str, camera: str) -> dict[str, Any]:
    """Every preset entry of a profile with a camera model."""
    return {**PROFILES.get(profile, {}), **CAMERA_PRESETS.get((profile, camera), {})}


def strip_preset(data: dict[str, Any], profile: str, camera: str) -> dict[str, Any]:
    """``data`` without the entries that still hold the preset values of ``profile`` with
    ``camera`` (used when a resolved configuration is loaded again under another profile or
    camera, so the old presets do not pass for the user's own settings)."""
    import copy

    out = copy.deepcopy(data)
    for dotted, value in preset_for(profile, camera).items():
        node: Any = out
        parts = dotted.split(".")
        for part in parts[:-1]:
            node = node.get(part) if isinstance(node, dict) else None
        if isinstance(node, dict) and node.get(parts[-1]) == value:
            del node[parts[-1]]
    return out


def profile_defaults(data: dict[str, Any]) -> dict[str, Any]:
    """The preset entries of ``data``'s profile that ``data`` does not set itself."""
    simulation, camera_section = data.get("simulation", {}), data.get("camera", {})
    if not isinstance(simulation, dict) or not isinstance(camera_section, dict):
        return {}  # the schema names the malformed section
    profile = simulation.get("profile", "paper")
    camera = camera_section.get("model", "gimbal")
    preset = preset_for(profile, camera)
    return {key: value for key, value in preset.items() if not has(data, key)}
