"""Rendered perception in the loop: the pause-and-resume integrator against the uninterrupted one
bit for bit, a rendered landing against the ideal camera's, losing the target (a blackout, a
wave-off that climbs and re-acquires), and the errors of a run that cannot render."""

from __future__ import annotations

import numpy as np
import pytest

from shipland.config.loader import ConfigError, load_scenario
from shipland.framework.runtime import RUN_PAUSED
from shipland.sim.layout import SIGNAL_SIZE, SIGNAL_SLICES
from shipland.sim.noise import step_noise
from shipland.sim.simulate import initial_state, simulate
from shipland.sim.wiring import build_loop
from shipland.vision.camera import CAMERA_FRAME_SIZE
from shipland.vision.camera_block import queue_frame_into

#: A start from which the 70 deg lens sees the target (Scenario A starts 47 deg off its axis),
#: a 30 Hz camera with 30 ms latency.
IN_VIEW = {"simulation.t0_s": 95.0, "simulation.profile": "improved",
           "helicopter.initial_position_m": [-1.0, 1.0, -4.0],
           "camera.frame_rate_hz": 30.0, "camera.latency_s": 0.03,
           "simulation.duration_s": 14.0}


def test_pausing_at_every_frame_and_going_on_is_the_uninterrupted_run_bit_for_bit():
    """The rendered camera's loop, paused at every capture with the ideal frame queued from
    Python, is the same loop run through (which queues that frame itself), and the loop of
    the ideal sampled camera (another diagram), bit for bit."""
    over = {"simulation.t0_s": 95.0, "simulation.duration_s": 2.0,
            "camera.frame_rate_hz": 30.0, "camera.latency_s": 0.05,
            "simulation.profile": "improved"}
    cfg = load_scenario("A", {**over, "camera.perception": "rendered"})
    loop = build_loop(cfg, 95.0, False)
    dt, n = cfg.simulation.dt_s, int(round(2.0 / cfg.simulation.dt_s))
    noise = step_noise(0, "paper", n + 1, 0.01, 0.01)
    x0 = initial_state(cfg, loop, noise[0])
    whole = np.empty((n + 2, SIGNAL_SIZE))
    carry_whole = loop.new_carry(x0)
    n_whole, code_whole = loop.integrate(carry_whole, noise, dt, n, whole, 1)
    paused = np.empty((n + 2, SIGNAL_SIZE))
    carry = loop.new_carry(x0)
    frame = np.empty(CAMERA_FRAME_SIZE)
    pauses = 0
    while True:
        n_paused, code = loop.integrate(carry, noise, dt, n, paused, 1, True)
        if code != RUN_PAUSED:
            break
        pauses += 1
        k = int(carry.cursor[0])
        frame[:] = carry.work.camera.frame  # the ideal frame, which the paused loop made
        queue_frame_into(carry.work.camera, frame, k, dt, cfg.camera.latency_s)
    assert pauses == 61  # 30 frames a second for 2 s, both ends included
    assert (n_paused, code) == (n_whole, code_whole)
    np.testing.assert_array_equal(paused[:n_paused], whole[:n_whole])
    np.testing.assert_array_equal(carry.x, carry_whole.x)
    ideal_cfg = load_scenario("A", over)
    ideal = build_loop(ideal_cfg, 95.0, False)
    assert ideal.diagram.source() != loop.diagram.source()
    np.testing.assert_array_equal(initial_state(ideal_cfg, ideal, noise[0]), x0)
    sampled = np.empty((n + 2, SIGNAL_SIZE))
    carry_ideal = ideal.new_carry(x0)
    assert ideal.integrate(carry_ideal, noise, dt, n, sampled, 1, True) == (n_whole, code_whole)
    np.testing.assert_array_equal(sampled[:n_whole], whole[:n_whole])


@pytest.fixture(scope="module")
def rendered_and_ideal():
    pytest.importorskip("cv2")
    ideal = simulate("A", overrides=IN_VIEW)
    rendered = simulate("A", overrides={**IN_VIEW, "camera.perception": "rendered"})
    return ideal, rendered


def test_a_rendered_landing_stays_close_to_the_ideal_camera(rendered_and_ideal):
    ideal, rendered = rendered_and_ideal
    assert ideal.status == rendered.status == "landed"
    m = rendered.metrics["perception"]
    assert m["frames"] == rendered.perception["time_s"].size > 200
    assert m["detected_fraction"] > 0.9
    assert m["corner_error_rms_px"] < 0.5
    assert m["wave_offs"] == 0
    # what the detector sees is close to the truth: the touchdown with it is close to the ideal
    a, b = ideal.metrics["contact"], rendered.metrics["contact"]
    assert abs(a["position_error_m"] - b["position_error_m"]) < 0.03
    assert b["position_error_m"] < 0.05 and abs(b["vertical_speed_mps"]) < 0.5
    assert abs(a["time_s"] - b["time_s"]) < 1.0
    # the image's deck attitude is logged beside the true one
    detected = rendered.perception["detected"]
    roll_error = (rendered.perception["deck_roll_image_rad"]
                  - rendered.perception["deck_roll_true_rad"])[detected]
    assert np.all(np.isfinite(roll_error)) and np.degrees(np.abs(roll_error)).max() < 15.0


def test_the_same_seed_renders_the_same_run(rendered_and_ideal):
    _, rendered = rendered_and_ideal
    again = simulate("A", overrides={**IN_VIEW, "camera.perception": "rendered",
                                     "simulation.duration_s": 3.0})
    for name in ("feature_measured", "position", "u_applied"):
        rows = again.signals[name].shape[0]
        np.testing.assert_array_equal(again.signals[name], rendered.signals[name][:rows])
    assert again.frames[0][1].tobytes() == rendered.frames[0][1].tobytes()


@pytest.mark.parametrize("scenario, t0", [("A", 95.0), ("B", 130.0)])
def test_a_half_second_blackout_mid_descent_is_reacquired(scenario, t0):
    pytest.importorskip("cv2")
    result = simulate(scenario, overrides={**IN_VIEW, "simulation.t0_s": t0,
                                           "camera.perception": "rendered",
                                           "camera.rendered.blackout": [4.0, 4.5]})
    log = result.perception
    dark = log["blackout"]
    assert dark.sum() == 15 and not log["detected"][dark].any()  # 0.5 s at 30 Hz
    after = log["time_s"] >= 4.5
    assert log["detected"][after][:3].all()  # found again at once
    assert result.metrics["perception"]["wave_offs"] == 0  # shorter than the wave-off time
    assert result.status == "landed"


@pytest.mark.parametrize("scenario, t0, low_pass_s", [("A", 95.0, 0.0), ("B", 130.0, 0.0),
                                                     ("A", 95.0, 1.0)])
def test_a_long_blackout_waves_off_climbs_on_dead_reckoning_and_reacquires(scenario, t0,
                                                                           low_pass_s):
    """2 s without the target: the wave-off starts 1 s after the last detection, the set-point
    climbs, the loop dead-reckons on the observer meanwhile (the helicopter stays over the deck
    instead of drifting with the disturbance), the target is found again when the camera sees
    again, the features hand over from the estimate to the detection, the wave-off ends and the
    helicopter lands; so it does with the dead reckoning on a low-pass of ``D_hat``."""
    pytest.importorskip("cv2")
    result = simulate(scenario, overrides={
        **IN_VIEW, "simulation.t0_s": t0, "camera.perception": "rendered",
        "camera.rendered.blackout": [3.0, 5.0], "simulation.duration_s": 20.0,
        "camera.rendered.blind_disturbance_time_constant_s": low_pass_s})
    m = result.metrics["perception"]
    log = result.perception
    assert m["wave_offs"] == 1
    waving = log["time_s"][log["wave_off"]]
    assert waving[0] == pytest.approx(3.0 + 1.0, abs=0.05)  # 1 s after the last detection
    assert waving[-1] < 5.0 + 0.2  # ended by the first frames after the blackout
    assert log["detected"][log["time_s"] >= 5.0][:3].all()  # found again at once
    t = result.time
    climbing = (t >= waving[0] + 0.05) & (t <= waving[-1])  # 0.03 s latency, then held
    set_point_rate = np.diff(result["q_d"][climbing, 2]) / np.diff(t[climbing])
    np.testing.assert_allclose(set_point_rate, 1.0, rtol=1e-6)  # the set-point climbs at 1 m/s
    height = result["ship_position"][:, 2] - result["position"][:, 2]
    lowest = height[(t >= 3.0) & (t <= waving[-1])].min()
    assert height[t <= waving[-1]][-1] > lowest + 0.2  # and so does the helicopter
    assert m["blind_descent_m"] < 0.6  # what its descent rate carries it on
    # dead reckoning: over the blind 2 s the helicopter drifts by decimetres (0.4-0.65 m), not
    # the 2-4 m that the disturbance carries it on propagated features; the target stays in view
    blind = (t >= 3.0) & (t <= 5.05)
    lateral = np.hypot(result["feature_error"][blind, 0], result["feature_error"][blind, 1])
    assert lateral.max() < 0.8
    assert result.status == "landed", result.message
    assert result.metrics["contact"]["position_error_m"] < 0.05


def test_rendered_perception_needs_a_frame_rate():
    with pytest.raises(ConfigError, match="camera.frame_rate_hz"):
        load_scenario("A", {"camera.perception": "rendered"})


def test_without_opencv_a_rendered_run_names_the_extra(monkeypatch):
    import sys

    from shipland.metadata import MissingExtraError

    monkeypatch.setitem(sys.modules, "cv2", None)
    with pytest.raises(MissingExtraError, match=r"shipland\[vision\]"):
        simulate("A", overrides={**IN_VIEW, "camera.perception": "rendered"})


def test_an_ideal_sampled_run_logs_no_wave_off_and_signals_are_unchanged():
    # the frame's wave-off slot is 0 for the ideal camera: q_d keeps the profile's value
    result = simulate("A", overrides={**IN_VIEW, "simulation.duration_s": 2.0})
    assert result.perception is None
    q_d = result.signals["q_d"]
    assert np.all(q_d[:, 2] <= q_d[0, 2] + 1e-12)  # the gated descent only goes down
    assert SIGNAL_SLICES["q_d"].stop <= SIGNAL_SIZE


def test_shipland_render_writes_the_frame_with_the_detection(tmp_path, capsys):
    pytest.importorskip("cv2")
    import cv2

    from shipland.cli import main

    out = tmp_path / "render"
    args = ["render", "A", "--t0", "95", "--profile", "improved", "--time", "2.0",
            "--set", "helicopter.initial_position_m=[-1.0, 1.0, -4.0]", "--out", str(out)]
    assert main(args) == 0
    image = cv2.imread(str(out / "frame-2.png"))
    assert image.shape == (480, 640, 3)
    assert "detected (big marker)" in capsys.readouterr().out
    # the outline is drawn in red on a grey frame
    red = (image[:, :, 2] > 200) & (image[:, :, 0] < 80) & (image[:, :, 1] < 80)
    assert red.sum() > 20
    assert main(["render", "A", "--time", "-1", "--out", str(out)]) == 2


def test_a_rendered_run_writes_its_contact_sheet(tmp_path):
    pytest.importorskip("cv2")
    from shipland.cli import main

    out = tmp_path / "run"
    args = ["run", "A", "--t0", "95", "--profile", "improved", "--duration", "3",
            "--set", "helicopter.initial_position_m=[-1.0, 1.0, -4.0]",
            "--set", "camera.perception=rendered", "--set", "camera.frame_rate_hz=30",
            "--no-report", "--out", str(out)]
    assert main(args) == 0
    sheet = out / "contact_sheet.png"
    assert sheet.read_bytes()[:4] == b"\x89PNG"
    import cv2

    video = cv2.VideoCapture(str(out / "camera.mp4"))
    frames = 0
    while video.read()[0]:
        frames += 1
    assert frames == 91  # every frame of 3 s at 30 Hz, both ends
    assert video.get(cv2.CAP_PROP_FRAME_WIDTH) == 320
    import json
    assert json.loads((out / "metrics.json").read_text())["perception"]["frames"] == 91


@pytest.mark.parametrize("scenario, t0", [("A", 95.0), ("B", 130.0)])
def test_a_rendered_camera_with_50_ms_latency_lands_as_the_ideal_camera(scenario, t0):
    """30 Hz and 50 ms on what the detector finds: with the latency compensated the touchdown is
    within a centimetre and a half second of the ideal camera's at every step (A: 2.7 against
    2.5 cm); uncompensated it misses the touchdown goals (h < 0 on the way, the target lost:
    in A it waves off and times out, in B it lands decimetres off)."""
    pytest.importorskip("cv2")
    base = {**IN_VIEW, "simulation.t0_s": t0}
    del base["camera.frame_rate_hz"], base["camera.latency_s"]
    ideal = simulate(scenario, overrides=base)
    late = {**base, "camera.frame_rate_hz": 30.0, "camera.latency_s": 0.05,
            "camera.perception": "rendered"}
    rendered = simulate(scenario, overrides=late)
    uncompensated = simulate(scenario, overrides={**late, "camera.latency_compensation": False})
    a, b = ideal.metrics["contact"], rendered.metrics["contact"]
    assert rendered.status == "landed" and rendered.metrics["min_h_m2"] >= 0.0
    assert abs(a["position_error_m"] - b["position_error_m"]) < 0.01
    assert b["position_error_m"] < 0.05 and abs(b["vertical_speed_mps"]) < 0.5
    assert abs(a["time_s"] - b["time_s"]) < 0.5
    contact = uncompensated.metrics["contact"]
    assert uncompensated.metrics["time_h_negative_s"] > 0.0
    assert contact is None or contact["position_error_m"] > 0.05
