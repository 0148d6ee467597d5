"""A controller of one's own (``shipland.control.interface``): the World with the built-in
controller is ``simulate`` bit for bit; the same law in Python and compiled with numba flies the
same numbers bit for bit; the observation is what the loop logged at each sample; the command is
held between samples and the plant's limits apply to it; a controller that fails is named in one
line (``controllers.py`` holds the controllers)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from controllers import (
    CompiledDamping,
    CompiledNaN,
    Damping,
    FeaturePD,
    Raises,
    ReturnsNaN,
    WrongShape,
)

from shipland.control.interface import ControllerError, load_controller
from shipland.control.observation import (
    OBSERVATION_FIELDS,
    OBSERVATION_SIZE,
    OBSERVATION_SLICES,
)
from shipland.sim.simulate import simulate
from shipland.sim.world import World

SHORT = {"simulation.t0_s": 95.0, "simulation.duration_s": 2.0}
HERE = Path(__file__).resolve().parent


def _same(a, b) -> list[str]:
    return [k for k in a.signals if not np.array_equal(a.signals[k], b.signals[k],
                                                       equal_nan=True)]


def test_the_world_with_the_built_in_controller_is_simulate_bit_for_bit():
    reference = simulate("A", overrides=SHORT)
    world = World("A", overrides=SHORT, rate_hz=50.0)
    obs = world.reset()
    times = [obs.time]
    while not world.done:
        times.append(world.step().time)
    assert _same(reference, world.result()) == []
    # a sample every 20 steps, the last step's too, then the observation where the run ended
    np.testing.assert_allclose(times[:-1], np.arange(101) * 0.02, atol=1e-12)
    last = reference.signals
    np.testing.assert_array_equal(obs.truth_position, last["position"][-1])
    np.testing.assert_array_equal(obs.features, last["feature_measured"][-1])
    assert world.result().metrics["min_h_m2"] == reference.metrics["min_h_m2"]


def test_a_law_in_python_and_compiled_flies_the_same_numbers_bit_for_bit():
    python = simulate("A", overrides=SHORT, controller=Damping())
    compiled = simulate("A", overrides=SHORT, controller=CompiledDamping())
    assert python.metrics["controller"].endswith("Damping")
    assert _same(python, compiled) == []
    assert python.metrics["status"] == compiled.metrics["status"]


def test_the_command_is_held_between_samples_and_the_plant_limits_apply():
    controller = Damping()
    result = simulate("A", overrides=SHORT, controller=controller)
    assert controller.calls == 101  # 0, 0.02, ..., 2.0 s: 50 Hz over 2 s and the first
    torque = result["torque_demand"]
    changes = np.flatnonzero(np.any(np.diff(torque, axis=0) != 0.0, axis=1)) + 1
    assert set(changes) <= set(range(0, 2001, 20))  # held between the 50 Hz samples
    assert len(changes) > 50

    class TooStrong(Damping):
        def __call__(self, obs):
            return [1e4, 100.0, -100.0, 0.0]

    strong = simulate("A", overrides=SHORT, controller=TooStrong())
    assert strong["thrust_demand"].max() == pytest.approx(1e4, rel=1e-12)
    assert strong["thrust"].max() == strong.config.helicopter.thrust_max_n
    assert np.abs(strong["torque"]).max() == strong.config.helicopter.torque_max_nm
    assert strong["saturated"].min() == 1.0


def test_the_observation_is_the_loop_at_each_sample():
    world = World("A", overrides=SHORT, command="thrust_torque", rate_hz=25.0)
    obs = world.reset(seed=3)
    assert obs.vector.shape == (OBSERVATION_SIZE,)
    assert set(obs.as_dict()) == {f.name for f in OBSERVATION_FIELDS}
    hover = world.config.helicopter.mass_kg * world.config.helicopter.gravity_mps2
    seen = []
    while not world.done:
        seen.append(obs.vector.copy())
        obs = world.step([hover, 0.0, 0.0, 0.0])
    seen = np.array(seen)
    signals = world.result().signals
    rows = np.rint(seen[:, 0] / 1e-3).astype(int)
    assert rows.size > 10
    np.testing.assert_array_equal(rows, np.arange(rows.size) * 40)  # 25 Hz at 1 kHz
    at = OBSERVATION_SLICES
    np.testing.assert_array_equal(seen[:, at["features"]], signals["feature_measured"][rows])
    np.testing.assert_array_equal(seen[:, at["truth_position"]], signals["position"][rows])
    np.testing.assert_array_equal(seen[:, at["truth_features"]], signals["feature"][rows])
    np.testing.assert_array_equal(seen[:, at["body_rates"]], signals["omega"][rows])
    assert np.isnan(seen[:, at["window"]]).all()  # t0 fixed: no window, no forecast
    assert np.isnan(seen[:, at["deck_forecast"]]).all()
    # hover: the accelerometer reads about -g along the body z axis
    g = world.config.helicopter.gravity_mps2
    assert abs(seen[1, at["specific_force"]][2] + g) < 0.5
    world.reset()
    with pytest.raises(ControllerError, match=r"shape \(2,\)"):
        world.step([1.0, 2.0])


#: A rendered 30 Hz camera with 30 ms latency, from a start where the lens sees the target.
RENDERED = {"simulation.t0_s": 95.0, "simulation.profile": "improved",
            "helicopter.initial_position_m": [-1.0, 1.0, -4.0], "camera.frame_rate_hz": 30.0,
            "camera.latency_s": 0.03, "simulation.duration_s": 0.4,
            "camera.perception": "rendered"}


@pytest.mark.parametrize("command", ["thrust_torque", None])
def test_with_the_rendered_camera_the_observation_holds_the_detector_s_corners_in_pixels(
        command):
    """The pixel corners are the detector's of the frame in use: undistorted, times the focal
    length, they are the observation's image points bit for bit; in the image; NaN with the
    ideal camera. Both for a controller of one's own and for the built-in loop's World."""
    pytest.importorskip("cv2", reason="the vision extra (OpenCV) is not installed")
    from shipland.perception.detect import undistort_corners
    from shipland.perception.perception import sensor_from_config

    world = World("A", overrides=RENDERED, command=command, rate_hz=100.0)
    obs = world.reset(seed=0)
    hover = world.config.helicopter.mass_kg * world.config.helicopter.gravity_mps2
    seen = []
    while not world.done:
        seen.append(obs.vector.copy())
        obs = world.step([hover, 0.0, 0.0, 0.0] if command else None)
    seen = np.array(seen)
    at = OBSERVATION_SLICES
    detected = seen[:, at["detected"]][:, 0] == 1.0
    assert detected.sum() > 20
    sensor = sensor_from_config(world.config.camera)
    lam = world.config.camera.focal_length_m
    for row in seen[detected]:
        corners = np.stack([row[at["pixel_u"]], row[at["pixel_v"]]], axis=1)
        assert ((corners > 0.0) & (corners < [sensor.width_px, sensor.height_px])).all()
        normalised = undistort_corners(sensor, corners)
        np.testing.assert_array_equal(lam * normalised[:, 0], row[at["image_u"]])
        np.testing.assert_array_equal(lam * normalised[:, 1], row[at["image_n"]])
    # the frames change: not one frame held all along
    assert len({tuple(r) for r in seen[detected][:, at["pixel_u"]]}) > 5
    ideal = World("A", overrides=SHORT, command="thrust_torque", rate_hz=50.0).reset()
    assert np.isnan(ideal.pixel_u).all() and np.isnan(ideal.pixel_v).all()


def test_a_feature_pd_with_an_attitude_command_comes_down_to_the_deck():
    result = simulate("A", overrides={"simulation.t0_s": 95.0, "simulation.duration_s": 12.0},
                      controller=FeaturePD())
    assert result.metrics["contact"] is not None
    assert result.metrics["contact"]["position_error_m"] < 0.2


@pytest.mark.parametrize(("controller", "words"), [
    (Raises(), "controllers.Raises raised ZeroDivisionError: no gain left at tau = 0.060 s"),
    (ReturnsNaN(), "controllers.ReturnsNaN returned a command that is not finite"),
    (WrongShape(), r"controllers.WrongShape returned a command of shape \(3,\), not \(4,\)"),
    (CompiledNaN(), "controllers.CompiledNaN gave a command that is not finite"),
])
def test_a_controller_that_fails_is_named_in_one_line(controller, words):
    with pytest.raises(ControllerError, match=words) as caught:
        simulate("A", overrides=SHORT, controller=controller)
    assert "\n" not in str(caught.value)


def test_a_rate_above_one_sample_a_step_is_refused():
    class Fast(Damping):
        rate_hz = 2000.0

    with pytest.raises(ControllerError, match="more than one sample a step"):
        simulate("A", overrides=SHORT, controller=Fast())


def test_controllers_load_from_a_module_or_a_file():
    assert type(load_controller("controllers:FeaturePD")).__name__ == "FeaturePD"
    assert type(load_controller(f"{HERE / 'controllers.py'}:Damping")).__name__ == "Damping"
    with pytest.raises(ControllerError, match="name the controller class"):
        load_controller(str(HERE / "controllers.py"))  # it defines several
    with pytest.raises(ControllerError, match="no such file"):
        load_controller("nowhere/mine.py")
    with pytest.raises(ControllerError, match="no module 'nowhere'"):
        load_controller("nowhere.mine:Mine")


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "shipland", *args], capture_output=True,
                          text=True, timeout=600, cwd=HERE)


def test_a_wrong_controller_on_the_command_line_is_one_line_and_exit_2(tmp_path):
    done = _cli("run", "A", "--controller", "nowhere/mine.py", "--out", str(tmp_path / "r"))
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0
    assert "--controller" in done.stderr and "no such file" in done.stderr
    assert "Traceback" not in done.stderr


def test_a_campaign_records_a_failing_controller_as_failed_runs_with_the_reason(tmp_path):
    from shipland.campaign import run_campaign

    result = run_campaign("A", 2, out_dir=tmp_path / "c", workers=0, progress=False,
                          plots=False, overrides={**SHORT, "simulation.duration_s": 0.2,
                                                  "simulation.controller":
                                                      f"{HERE / 'controllers.py'}:Raises"})
    rows = result.table.to_pylist()
    assert [row["status"] for row in rows] == ["failed", "failed"]
    assert all("controllers.py:Raises raised ZeroDivisionError" in row["error"] for row in rows)
    good = run_campaign("A", 2, out_dir=tmp_path / "d", workers=0, progress=False, plots=False,
                        overrides={**SHORT, "simulation.duration_s": 0.2,
                                   "simulation.controller": f"{HERE / 'controllers.py'}:Damping"})
    assert [row["controller"] for row in good.table.to_pylist()] == ["controllers.py:Damping"] * 2
    assert good.replay(1).metrics["min_h_m2"] == good.table.to_pylist()[1]["min_h_m2"]
