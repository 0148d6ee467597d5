"""Typed scenario schema (pydantic, ``extra="forbid"``): the one source of every parameter.

Every field name carries its unit (``mass_kg``, ``dt_s``). Gains of the paper's Section V keep the
paper's symbols in their names (``k_gamma``, ``chi``). A scenario file (TOML) fills this schema; the
built-in Scenarios A and B live in ``shipland/config/scenarios/``.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from shipland.numerics.ar_limits import (
    MAX_SCAN_ORDER,
    default_max_order,
    minimum_samples,
    whole_steps,
)


def span(low: float, high: float, *, above: bool = False, below: bool = False) -> Any:
    """A float in ``[low, high]``: what the quantity can be (``above``: ``low`` itself
    excluded, ``below``: ``high`` excluded). Every number of a scenario has such a range."""
    return Annotated[float, Field(**{"gt" if above else "ge": low, "lt" if below else "le": high})]


def vec(low: float, high: float, *, above: bool = False, size: int = 3) -> Any:
    """A list of ``size`` floats, each in ``[low, high]`` (``above``: ``low`` excluded)."""
    return Annotated[list[span(low, high, above=above)], Field(min_length=size, max_length=size)]


#: A gain of a control law (the paper's symbols): positive, at most 10^4.
Gain = Annotated[float, Field(ge=1e-6, le=1e4)]

NoiseMode = Literal["paper", "centered", "none"]
Profile = Literal["paper", "improved"]
#: Largest side (px) of a rendered image.
MAX_IMAGE_PX = 4096
#: Seeds are stored in int64 table columns (campaign rows, Parquet).
MAX_SEED = 2**63 - 1


class _Model(BaseModel):
    # allow_inf_nan=False: inf, -inf and nan are rejected in every float field, lists included
    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)


class SimulationConfig(_Model):
    """Time grid, seed, profile and switches of one landing run."""

    dt_s: Annotated[float, Field(gt=0, le=0.05)] = 1e-3
    duration_s: Annotated[float, Field(gt=0, le=3600)] = 20.0
    t0_s: Annotated[float | None, Field(ge=0, le=1e5)] = Field(
        default=None,
        description="switching time of the landing phase; null: from the ship-motion predictor",
    )
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] = 0
    profile: Profile = Field(
        default="paper",
        description="paper: as published; improved: the presets of shipland/config/profiles.py",
    )
    controller: Annotated[str | None, Field(min_length=1, max_length=4096)] = Field(
        default=None,
        description="a controller of one's own (docs/controller.md): module:Class, or a path "
                    "to a .py file (FILE.py or FILE.py:Class); null: the profile's built-in "
                    "controller",
    )
    noise: NoiseMode = "paper"
    stop_at_contact: bool | None = Field(
        default=None,
        description="end the run when the gear meets the deck; null: the profile's rule "
                    "(paper regulates for the whole duration, improved stops)",
    )
    divergence_distance_m: span(0.0, 1e4, above=True) = 100.0
    divergence_rate_radps: span(0.0, 1e4, above=True) = 200.0
    log_period_s: Annotated[float | None, Field(gt=0, le=3600)] = Field(
        default=None,
        description="log one row every this many seconds, a whole number of steps (null: "
                    "every step); metrics are then computed from the logged rows",
    )

    @model_validator(mode="after")
    def _consistent_steps(self) -> SimulationConfig:
        if self.dt_s > self.duration_s:
            raise ValueError(f"dt_s: the step ({self.dt_s:g} s) must not exceed duration_s "
                             f"({self.duration_s:g} s)")
        if self.log_period_s is not None and (
                self.log_period_s < self.dt_s or whole_steps(self.log_period_s, self.dt_s) is None):
            raise ValueError(f"log_period_s: must be a whole number of steps dt_s = "
                             f"{self.dt_s:g} s (got {self.log_period_s:g} s)")
        return self

    @property
    def log_every_steps(self) -> int:
        """Steps between logged rows (1: every step)."""
        if self.log_period_s is None:
            return 1
        return whole_steps(self.log_period_s, self.dt_s) or 1


#: The airframes a scenario may name (``helicopter.airframe``): the ratio of the rotor's thrust
#: limit to the helicopter's weight, with its source. ``paper``: Section V's 85 N for 7.4 kg
#: (1.17); ``rmax_lift``: the paper's mass and inertia with the lift margin of the Yamaha RMAX,
#: its maximum take-off weight over its empty weight, 94 kg / 64 kg = 1.47 (the figures of the
#: FAA's 2015 Section 333 exemption for the RMAX Type II G); the rotor lifts at least its
#: maximum take-off weight, so the ratio is a lower bound of what the RMAX's rotor gives.
AIRFRAME_THRUST_TO_WEIGHT: dict[str, float | None] = {"paper": None, "rmax_lift": 94.0 / 64.0}


class HelicopterConfig(_Model):
    """Rigid-body model (11) and actuator limits (Section V)."""

    airframe: Literal["paper", "rmax_lift"] = Field(
        default="paper",
        description="paper: the limits of Section V (thrust_max_n as given, 85 N); rmax_lift: "
                    "the thrust limit set to the Yamaha RMAX's ratio of maximum take-off to "
                    "empty weight, 94 / 64 = 1.47, times mass_kg gravity_mps2 (106.6 N for the "
                    "paper's 7.4 kg); the mass, inertia and torque limit stay as given")
    mass_kg: span(0.05, 5e4) = Field(default=7.4, description="from a small drone to a heavy "
                                                             "helicopter")
    inertia_kgm2: vec(1e-5, 1e6) = Field(default=[0.16, 0.3, 0.31], description="diagonal of J")
    gravity_mps2: span(9.7, 9.9) = Field(default=9.81, description="the Earth's, at sea level")
    thrust_max_n: span(0.0, 1e6, above=True) = 85.0
    torque_max_nm: span(0.0, 1e6, above=True) = 20.0
    initial_position_m: vec(-1e4, 1e4) = [-3.0, 3.0, -4.0]
    initial_velocity_mps: vec(-100.0, 100.0) = [0.0, 0.0, 0.0]
    initial_euler_zyx_deg: vec(-360.0, 360.0) = Field(
        default=[10.0, -10.0, 0.0],
        description="[yaw, pitch, roll] of angle2quat in MATLAB's default ZYX order")
    initial_angular_velocity_radps: vec(-50.0, 50.0) = [0.0, 0.0, 0.0]

    @model_validator(mode="after")
    def _airframe_thrust(self) -> HelicopterConfig:
        ratio = AIRFRAME_THRUST_TO_WEIGHT[self.airframe]
        if ratio is None:
            return self
        thrust = ratio * self.mass_kg * self.gravity_mps2
        given = self.thrust_max_n
        if "thrust_max_n" in self.model_fields_set and abs(given - thrust) > 1e-9 * thrust:
            raise ValueError(f"thrust_max_n: airframe {self.airframe!r} sets it to "
                             f"{ratio:.4g} m g = {thrust:.6g} N; give the airframe or the "
                             f"thrust limit, not both (got {given:g} N)")
        object.__setattr__(self, "thrust_max_n", thrust)
        return self



class RenderedCameraConfig(_Model):
    """A rendered camera image and a marker detector (``camera.perception = "rendered"``,
    ``shipland/perception/perception.py``): the sensor, the marker board, the detector's gates and
    what the loop does when it loses the target."""

    width_px: Annotated[int, Field(ge=64, le=MAX_IMAGE_PX)] = Field(
        default=640, description="the gimbal camera's sensor (a body-fixed camera's image is "
                                 "its field of view at focal_length_px)")
    height_px: Annotated[int, Field(ge=48, le=MAX_IMAGE_PX)] = 480
    horizontal_fov_deg: Annotated[float, Field(gt=5.0, lt=170.0)] = 70.0
    focal_length_px: Annotated[float, Field(gt=0.0, le=10000.0)] | None = Field(
        default=None, description="the lens's focal length in pixels (null: from width_px and "
                                  "horizontal_fov_deg, 457 px). A body-fixed camera's image is "
                                  "the field of view its visibility filter keeps the target in "
                                  "(camera.fov_shape: the circle camera.fov_radius_m, or the "
                                  "rectangle camera.fov_half_widths_m, at "
                                  "camera.focal_length_m) at this focal length")
    k1: Annotated[float, Field(ge=-1.0, le=1.0)] = Field(default=0.0, description="radial "
                                                         "distortion r^2 coefficient")
    k2: Annotated[float, Field(ge=-1.0, le=1.0)] = Field(default=0.0, description="radial "
                                                         "distortion r^4 coefficient")
    exposure_s: Annotated[float, Field(ge=0.0, le=0.1)] | None = Field(
        default=None, description="exposure time: motion blur of the camera's and the deck's "
                                  "motion during it (null: 4 ms for the gimbal, 1 ms for a "
                                  "body-fixed camera, which turns with the body)")
    pixel_noise: Annotated[float, Field(ge=0.0, le=50.0)] = Field(
        default=2.0, description="standard deviation of the pixel noise (grey levels of 255)")
    edge_margin_px: Annotated[float, Field(ge=0.0, le=50.0)] = Field(
        default=2.0, description="corners closer to the image edge are rejected")
    max_jump_px: span(0.0, 4096.0, above=True) = Field(
        default=40.0, description="a corner that moved more since the last detection is "
                                  "rejected")
    wave_off_after_s: span(0.0, 60.0, above=True) = Field(
        default=1.0, description="time without a detection after which the helicopter climbs "
                                 "instead of descending blind")
    wave_off_height_m: span(0.0, 100.0, above=True) = Field(
        default=6.0, description="feature height q_d z (about the height above the deck) of the "
                                 "climb of a wave-off")
    wave_off_climb_rate_mps: span(0.0, 20.0, above=True) = Field(
        default=1.0, description="rate at which the set-point of a wave-off climbs to "
                                 "wave_off_height_m (with the gated descent; without it, the "
                                 "set-point steps there)")
    reacquire_frames: Annotated[int, Field(ge=1, le=100)] = Field(
        default=3, description="consecutive detections that end a wave-off")
    reacquire_blend_s: Annotated[float, Field(ge=0.0, le=10.0)] = Field(
        default=1.0, description="after blind frames, the time over which the features hand "
                                 "over from the dead-reckoned estimate to the detection (0: at "
                                 "once)")
    start_in_view: bool = Field(
        default=True, description="start the landing phase where the camera sees the target "
                                  "(its four corners inside the image by edge_margin_px): a "
                                  "start from which it does not is moved towards the target at "
                                  "its height, where the approach before t0 would have brought "
                                  "the helicopter (false: start at "
                                  "helicopter.initial_position_m as given)")
    start_margin_px: Annotated[float, Field(ge=0.0, le=1000.0)] | None = Field(
        default=None, description="with start_in_view, how far inside the image's border the "
                                  "moved start puts the target's corners (px; null: "
                                  "edge_margin_px, on the border the detector accepts: a deck "
                                  "that moves in the first frames can carry the marker out)")
    blind_disturbance_time_constant_s: Annotated[float, Field(ge=0.0, le=60.0)] = Field(
        default=0.0, description="while blind, the dead reckoning runs on D_hat low-passed over "
                                 "the frames with a detection at this time constant (s; 0: "
                                 "D_hat as it was at the last detection, which the noise of the "
                                 "frames just before a loss can leave at its bound)")
    reacquire_blend_after_s: Annotated[float, Field(ge=0.0, le=10.0)] = Field(
        default=0.2, description="a loss at least this long is handed over (reacquire_blend_s); "
                                 "after a shorter one, over which the dead reckoning drifts by "
                                 "less than a frame's step, the detection is used as it is and "
                                 "a hand-over in progress goes on as it was")
    blackout: vec(0.0, 1e5, size=2) | None = Field(
        default=None, description="[start, end] (s) of a camera blackout: no image at all")


class CameraConfig(_Model):
    """Pinhole camera (Section III.C) and its field of view (60).

    ``gimbal``: the image plane is the virtual plane (a pan-tilt camera, Remark 6, the paper's
    case). ``strapdown``: the camera is fixed to the body, mounted at ``mount_offset_m`` from the
    centre of mass with its axis tilted by ``tilt_deg`` about the body y axis; the controller
    uses features derotated with the measured attitude, the visibility filter constrains the real
    image (``shipland/vision/strapdown.py``).
    """

    model: Literal["gimbal", "strapdown"] = "gimbal"
    mount_offset_m: vec(-10.0, 10.0) = [0.0, 0.0, 0.0]
    tilt_deg: Annotated[float, Field(ge=-60, le=60)] = 0.0
    fov_shape: Literal["circle", "rectangle"] = "circle"
    fov_half_widths_m: vec(0.0, 0.1, above=True, size=2) = Field(
        default=[6e-3, 4.5e-3], description="rectangular sensor: half-widths [a, b] (m)")
    focal_length_m: span(1e-4, 1.0) = 3.2e-3
    fov_radius_m: span(0.0, 0.1, above=True) = Field(default=7e-3,
                                                     description="iota, visible radius (60)")
    desired_depth_m: span(0.0, 10.0, above=True) = Field(
        default=0.1, description="z*: camera to landing-gear height (Remark 1)")
    stop_when_target_lost: bool = Field(
        default=False,
        description="end the run as target_lost as soon as a point leaves the field of view",
    )
    feature_filter_time_constant_s: span(0.0, 10.0) = Field(
        default=0.0,
        description="first-order low-pass on the measured features before the controller and "
                    "the observer; 0: off (paper)",
    )
    frame_rate_hz: Annotated[float | None, Field(gt=0, le=1e4)] = Field(
        default=None,
        description="frames per second: the measured features and the image the filter sees "
                    "are captured at this rate and held in between (null: at every step of "
                    "the integrator, as in the paper)",
    )
    latency_s: span(0.0, 10.0) = Field(
        default=0.0,
        description="time from a frame's capture to its use by the controller and the filter "
                    "(needs frame_rate_hz)",
    )
    latency_compensation: bool = Field(
        default=False,
        description="run the velocity observer on the frames' capture time, with the inputs of "
                    "then, and predict the features and the velocity over the latency from the "
                    "inputs since (a Smith predictor); off: the controller and the observer use "
                    "each frame as if it were of now. Acts only with a latency",
    )
    perception: Literal["ideal", "rendered"] = Field(
        default="ideal",
        description="ideal: the target points projected exactly, with the noise of Section V; "
                    "rendered: a rendered image and a marker detector (camera.rendered; needs "
                    "frame_rate_hz and the vision extra)",
    )
    rendered: RenderedCameraConfig = RenderedCameraConfig()

    def rendered_focal_length_px(self) -> float:
        """The rendered lens's focal length (px): ``rendered.focal_length_px``, or that of
        ``rendered.horizontal_fov_deg`` across ``rendered.width_px``."""
        rendered = self.rendered
        if rendered.focal_length_px is not None:
            return float(rendered.focal_length_px)
        return 0.5 * rendered.width_px / math.tan(math.radians(0.5 * rendered.horizontal_fov_deg))

    def rendered_image_px(self) -> tuple[int, int, float | None]:
        """Width and height (px) of the rendered image and the radius (px) of its image circle
        (``None`` for a rectangle). The gimbal's is ``rendered``'s sensor. A body-fixed camera's
        image is the field of view in which its visibility filter keeps the target, at the
        lens's focal length in pixels: the circle of ``fov_radius_m`` or the rectangle of
        ``fov_half_widths_m`` on the image plane at ``focal_length_m``, so that what the filter
        holds in view is what the image shows."""
        if self.model != "strapdown":
            return self.rendered.width_px, self.rendered.height_px, None
        scale = self.rendered_focal_length_px() / self.focal_length_m  # px per metre of plane
        if self.fov_shape == "rectangle":
            a, b = self.fov_half_widths_m
            return max(16, round(2.0 * a * scale)), max(16, round(2.0 * b * scale)), None
        radius = self.fov_radius_m * scale
        side = max(16, 2 * math.ceil(radius))
        return side, side, radius


class TargetConfig(_Model):
    """Visual target: corners of a square on the deck, centred on the landing point."""

    half_side_m: span(0.0, 50.0, above=True) = 0.1


class SinusoidSum(_Model):
    """``sum_k amplitude_k sin(frequency_k t + phase_k)``; lists of equal length."""

    amplitudes: list[span(-100.0, 100.0)] = Field(
        default=[], description="m: a ship's surge, sway or heave (rad: its roll or pitch)")
    frequencies_radps: list[span(0.0, 100.0)] = []
    phases_rad: list[span(-2 * math.pi, 2 * math.pi)] | None = None

    @model_validator(mode="after")
    def _same_length(self) -> SinusoidSum:
        n = len(self.amplitudes)
        if len(self.frequencies_radps) != n:
            raise ValueError("frequencies_radps: must have as many entries as amplitudes")
        if self.phases_rad is not None and len(self.phases_rad) != n:
            raise ValueError("phases_rad: must have as many entries as amplitudes")
        return self


class AngleSinusoidSum(SinusoidSum):
    """A :class:`SinusoidSum` of angles (rad): a ship's roll or pitch, each amplitude at most a
    quarter turn."""

    amplitudes: list[span(-math.pi / 2, math.pi / 2)] = []


class WaveSystemConfig(_Model):
    """One wave system of a spectral sea (``shipland.ship.spectra``, ``shipland.ship.sea``)."""

    spectrum: Literal["jonswap", "pierson_moskowitz", "torsethaugen"] = "jonswap"
    hs_m: Annotated[float, Field(gt=0, le=20)] = 3.25
    tp_s: Annotated[float, Field(ge=2, le=30)] = 9.7
    gamma: Annotated[float, Field(ge=1, le=10)] = Field(
        default=3.3, description="JONSWAP peak enhancement (ignored by the other spectra)")
    from_direction_deg: Annotated[float, Field(ge=-360, le=360)] = Field(
        default=45.0, description="where the waves come from, clockwise from north (x)")
    spreading_s: Annotated[float, Field(gt=0, le=100)] | None = Field(
        default=None, description="cos-2s spreading exponent; unset: long-crested")


class FrigateConfig(_Model):
    """Parametric RAO model of the ship (``shipland.ship.sea.FrigateModel``; a model, not data)."""

    length_m: Annotated[float, Field(gt=0, le=400)] = 120.0
    beam_m: Annotated[float, Field(gt=0, le=80)] = 14.5
    draft_m: Annotated[float, Field(ge=0, le=30)] = 4.5
    heave_period_s: Annotated[float, Field(gt=0, le=60)] = 6.3
    heave_damping: Annotated[float, Field(gt=0, le=2)] = 0.30
    pitch_period_s: Annotated[float, Field(gt=0, le=60)] = 6.0
    pitch_damping: Annotated[float, Field(gt=0, le=2)] = 0.30
    roll_period_s: Annotated[float, Field(gt=0, le=60)] = 10.5
    roll_damping: Annotated[float, Field(gt=0, le=2)] = 0.06
    horizontal_gain: Annotated[float, Field(ge=0, le=1)] = 0.5


class SpectralShipConfig(_Model):
    """``ship.model = "spectral"``: a ship sailing through a sea of wave spectra."""

    wind_sea: WaveSystemConfig = WaveSystemConfig()
    swell: WaveSystemConfig | None = None
    speed_kn: Annotated[float, Field(ge=0, le=40)] = 15.0
    heading_deg: Annotated[float, Field(ge=-360, le=360)] = 0.0
    deck_lever_arm_m: vec(-500.0, 500.0) = Field(
        default=[-45.0, 0.0, -6.0],
        description="flight deck centre from the centre of gravity, ship axes (x fwd, z down)")
    n_components: Annotated[int, Field(ge=64, le=20000)] = 1000
    random_amplitudes: bool = True
    ramp_s: Annotated[float, Field(ge=0, le=600)] = 0.0
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] | None = Field(
        default=None, description="sea realisation; unset: the run's own stream (simulation.seed)")
    grid_rate_hz: Annotated[float, Field(ge=10, le=10000)] = Field(
        default=100.0, description="deck motion is precomputed at this rate and interpolated")
    rao: Literal["frigate", "frigate-bem"] = Field(
        default="frigate",
        description="the ship's RAOs: frigate, the parametric frigate of ship.spectral.frigate "
                    "(shipland.ship.sea); frigate-bem, the table of that frigate's hull "
                    "computed by a boundary-element solver and shipped with shipland "
                    "(shipland.ship.bem, shipland rao)")
    frigate: FrigateConfig = FrigateConfig()
    rao_table: str | None = Field(
        default=None, description="RAO table file (shipland.ship.rao_table) instead of frigate")

    @model_validator(mode="after")
    def _one_source_of_raos(self) -> SpectralShipConfig:
        if self.rao_table and self.rao != "frigate":
            raise ValueError(f"rao_table: give a table file or rao = {self.rao!r}, not both")
        return self


class RecordedShipConfig(_Model):
    """``ship.model = "recorded"``: deck motion from a file (``shipland.ship.recorded``)."""

    path: str | None = Field(default=None, description="CSV or Parquet: time_s and the 6 DOF")
    grid_rate_hz: Annotated[float, Field(ge=10, le=10000)] = 100.0


class FlightDeckConfig(_Model):
    """The flight deck's outline: a rectangle in the deck plane (deck axes: x forward, y to
    starboard) with the landing spot, the target's centre, on it. Gear that crosses the deck's
    plane outside it has met the water or the ship's structure beyond the deck (``missed_deck``);
    the rendered camera's deck covers the same outline, the sea lies beyond it. The default is a
    frigate's deck (about 20 m x 14 m, the beam) with the spot at its centre."""

    length_m: Annotated[float, Field(gt=0, le=1000)] = Field(
        default=20.0, description="along the deck's x axis (fore and aft)")
    width_m: Annotated[float, Field(gt=0, le=1000)] = Field(
        default=14.0, description="along the deck's y axis (athwartships)")
    spot_m: vec(-500.0, 500.0, size=2) = Field(
        default=[0.0, 0.0], description="the landing spot from the outline's centre, deck axes "
                                        "[forward, starboard] (m)")

    @model_validator(mode="after")
    def _spot_on_deck(self) -> FlightDeckConfig:
        x, y = self.spot_m
        if not (abs(x) < 0.5 * self.length_m and abs(y) < 0.5 * self.width_m):
            raise ValueError(f"spot_m: the spot must lie on the deck, within "
                             f"+-{0.5 * self.length_m:g} m fore and aft and "
                             f"+-{0.5 * self.width_m:g} m athwartships of its centre (got "
                             f"{self.spot_m})")
        return self

    def bounds_from_spot_m(self) -> tuple[float, float, float, float]:
        """The outline as ``(x_min, x_max, y_min, y_max)`` (m) in deck axes from the spot."""
        x, y = self.spot_m
        half_l, half_w = 0.5 * self.length_m, 0.5 * self.width_m
        return (-half_l - x, half_l - x, -half_w - y, half_w - y)


class ShipConfig(_Model):
    """Ship motion: ``sinusoids`` (Section V: drift plus sums of sines; roll and pitch in absolute
    time), ``spectral`` (wave spectra and the ship's RAOs, ``spectral``) or ``recorded`` (deck
    motion from a file, ``recorded``)."""

    model: Literal["sinusoids", "spectral", "recorded"] = "sinusoids"
    spectral: SpectralShipConfig = SpectralShipConfig()
    recorded: RecordedShipConfig = RecordedShipConfig()
    drift_mps: vec(-30.0, 30.0) = [0.5, 0.0, 0.0]
    surge_m: SinusoidSum = SinusoidSum()
    sway_m: SinusoidSum = SinusoidSum(amplitudes=[0.2, 0.6], frequencies_radps=[0.6, 0.4])
    heave_m: SinusoidSum = SinusoidSum(amplitudes=[0.12, 0.2], frequencies_radps=[0.8, 0.7])
    roll_rad: AngleSinusoidSum = AngleSinusoidSum(
        amplitudes=[0.021, 0.043, 0.029, 0.022], frequencies_radps=[0.46, 0.54, 0.62, 0.7]
    )
    pitch_rad: AngleSinusoidSum = AngleSinusoidSum(
        amplitudes=[0.0005, 0.00964, 0.00725, 0.00845], frequencies_radps=[0.46, 0.54, 0.7, 0.82]
    )
    yaw: Literal["bearing", "zero"] = Field(
        default="bearing", description="bearing: psi_s = atan2(y_s, x_s) as printed"
    )
    flight_deck: FlightDeckConfig = FlightDeckConfig()

    @model_validator(mode="after")
    def _recorded_needs_a_file(self) -> ShipConfig:
        if self.model == "recorded" and not self.recorded.path:
            raise ValueError("recorded.path: ship.model = recorded needs the record's file")
        return self


class TurbulenceConfig(_Model):
    """Dryden turbulence of MIL-HDBK-1797 over the deck (``shipland/wind/turbulence.py``)."""

    model: Literal["dryden", "none"] = "dryden"
    wind_20ft_kn: span(0.0, 100.0) | None = Field(
        default=None, description="wind speed at 20 ft that sets the low-altitude intensities "
                                  "(null: the true wind, from the wind over the deck and the "
                                  "ship's velocity)")
    sigma_mps: vec(0.0, 30.0) | None = Field(
        default=None, description="intensities u, v, w given directly (null: from the handbook)")
    length_m: vec(0.0, 1e4, above=True) | None = Field(
        default=None, description="scale lengths u, v, w given directly (null: from the handbook)")
    reference_height_m: Annotated[float, Field(ge=3.048, le=304.8)] = Field(
        default=10.0, description="height above the sea of the handbook's formulas (10-1000 ft)")
    rotor_diameter_m: span(0.0, 50.0, above=True) = Field(
        default=1.8, description="span b of the angular-rate forms p_g, q_g, r_g")
    grid_rate_hz: Annotated[float, Field(ge=10.0, le=2000.0)] = Field(
        default=100.0, description="rate of the precomputed realisation the loop interpolates")
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] | None = Field(
        default=None, description="fixed turbulence (null: each run's own wind stream)")


class GustConfig(_Model):
    """A discrete ``1 - cos`` gust (MIL-HDBK-1797) at the helicopter, inertial NED axes."""

    start_s: span(0.0, 1e5) = 0.0
    duration_s: span(0.0, 600.0, above=True) = 2.0
    amplitude_mps: span(-50.0, 50.0) = 3.0
    direction: vec(-1e3, 1e3) = [0.0, 1.0, 0.0]

    @model_validator(mode="after")
    def _direction_not_zero(self) -> GustConfig:
        if not any(abs(v) > 0.0 for v in self.direction):
            raise ValueError("direction: a gust needs a non-zero direction vector")
        return self


class AirwakeConfig(_Model):
    """Parametric airwake behind the hangar (``shipland/wind/airwake.py``): a model scaled with
    the wind over the deck, not CFD data."""

    enabled: bool = True
    hangar_distance_m: span(0.0, 500.0, above=True) = Field(
        default=10.0, description="hangar face ahead of the landing point")
    hangar_height_m: span(0.0, 100.0, above=True) = Field(
        default=5.0, description="hangar roof above the deck")
    hangar_half_width_m: span(0.0, 100.0, above=True) = 6.0
    deficit: Annotated[float, Field(ge=0.0, le=1.0)] = Field(
        default=0.4, description="fraction of the wind over the deck lost in the recirculation")
    downdraft: Annotated[float, Field(ge=0.0, le=1.0)] = Field(
        default=0.15, description="peak downdraft as a fraction of the wind over the deck")
    recirculation_length_m: span(0.0, 1e3, above=True) = Field(
        default=10.0, description="decay length of the deficit; the downdraft peaks there")
    shear_thickness_m: span(0.0, 100.0, above=True) = Field(
        default=1.0, description="shear-layer thickness at the hangar edge")
    shear_growth: span(0.0, 10.0) = Field(
        default=0.1, description="growth of the shear-layer thickness per metre downstream")
    shear_turbulence: span(0.0, 10.0) = Field(
        default=1.0, description="extra turbulence intensity at the shear layer's centre, as a "
                                 "fraction of the ambient")
    turbulence_decay_m: span(0.0, 1e4, above=True) = Field(
        default=20.0, description="decay length of the shear layer's extra turbulence")


class AeroConfig(_Model):
    """Linear aerodynamics of the helicopter in the air (``shipland/wind/aero.py``)."""

    drag_per_mass_1ps: vec(0.0, 100.0) = Field(
        default=[0.05, 0.15, 0.6],
        description="-X_u, -Y_v, -Z_w (1/s): force per unit mass per m/s of air velocity "
                    "relative to the body, body axes (z: the thrust change with inflow)")
    hub_height_m: span(0.0, 10.0) = Field(
        default=0.25, description="rotor hub above the centre of mass: the in-plane drag's arm")
    yaw_stiffness_nm_per_mps: span(0.0, 1e4) = Field(
        default=0.2, description="weathercock yaw moment of the tail per m/s of side wind")
    rate_moment_nm_per_radps: vec(0.0, 1e4) = Field(
        default=[0.5, 0.5, 0.0], description="moment per rad/s of the angular-rate gusts")



class WindConfig(_Model):
    """Wind over the deck (``disturbance.model = "wind"``): the mean wind relative to the ship,
    its turbulence, discrete gusts and the hangar's airwake, turned into d_t and d_tau by the
    helicopter's aerodynamics (``shipland/wind/``)."""

    over_deck_kn: Annotated[float, Field(ge=0.0, le=100.0)] = Field(
        default=20.0, description="mean wind speed relative to the ship (kn)")
    from_deg: Annotated[float, Field(ge=-180.0, le=180.0)] = Field(
        default=0.0, description="where the wind over the deck comes from, from the bow, "
                                 "positive to starboard (0: head wind)")
    turbulence: TurbulenceConfig = TurbulenceConfig()
    gusts: list[GustConfig] = []
    airwake: AirwakeConfig = AirwakeConfig()
    aero: AeroConfig = AeroConfig()


#: Fields of ``disturbance`` renamed in shipland 0.2 (old name: new name); a file that uses the
#: old name still reads.
RENAMED_DISTURBANCE_FIELDS = {"force_sin_amplitude": "force_sin_amplitude_mps2",
                              "force_cos_amplitude": "force_cos_amplitude_mps2"}


class DisturbanceConfig(_Model):
    """External disturbances ``d_t``, ``d_tau``: those of Section V (bias + a sin(w t) +
    b cos(w' t), ``model = "sinusoids"``) or the wind's (``model = "wind"``, :class:`WindConfig`;
    the sinusoid fields are then unused)."""

    model: Literal["sinusoids", "wind"] = "sinusoids"
    wind: WindConfig = WindConfig()

    force_units: Literal["acceleration", "newton"] = Field(
        default="acceleration",
        description="acceleration: d_t is added to V_dot as m/s^2 (docs/paper-corrections.md §2); "
                    "newton: the force amplitudes are the paper's numbers read as N and divided "
                    "by m",
    )
    force_sin_amplitude_mps2: vec(-50.0, 50.0) = [-0.44, 0.45, -0.23]
    force_sin_frequency_radps: vec(0.0, 100.0) = [0.5, 0.5, 0.5]
    force_cos_amplitude_mps2: vec(-50.0, 50.0) = [0.45, -0.44, 0.23]
    force_cos_frequency_radps: vec(0.0, 100.0) = [0.5, 0.5, 0.5]
    torque_bias_nm: vec(-1e4, 1e4) = [0.3, 0.3, 0.3]
    torque_sin_amplitude_nm: vec(-1e4, 1e4) = [-0.04, 0.05, -0.03]
    torque_sin_frequency_radps: vec(0.0, 100.0) = [0.5, 0.5, 0.5]
    torque_cos_amplitude_nm: vec(-1e4, 1e4) = [0.05, -0.04, 0.03]
    torque_cos_frequency_radps: vec(0.0, 100.0) = [0.5, 0.5, 0.5]
    scale: span(0.0, 10.0) = Field(
        default=1.0, description="multiplies every amplitude and the bias (Scenario B: 1.5)"
    )

    @model_validator(mode="before")
    @classmethod
    def _renamed_fields(cls, data: Any) -> Any:
        """Read the names of shipland 0.1 (``force_sin_amplitude``, ``force_cos_amplitude``),
        which carried no unit, as the fields that replaced them."""
        if isinstance(data, dict):
            for old, new in RENAMED_DISTURBANCE_FIELDS.items():
                if old in data:
                    if new in data:
                        raise ValueError(f"{old}: renamed {new}; give only {new}")
                    data = {(new if k == old else k): v for k, v in data.items()}
        return data


class NoiseConfig(_Model):
    """Measurement noise of Section V; its distribution is ``simulation.noise``."""

    feature_amplitude_m: span(0.0, 1.0) = 0.01
    attitude_amplitude_rad: span(0.0, 0.5) = 0.01
    heave_rate_amplitude_mps: span(0.0, 5.0) = Field(
        default=0.01, description="noise of the deck heave rate the predictor reads (with "
                                  "prediction.heave_rate_threshold_mps)")
    heave_amplitude_m: span(0.0, 5.0) = Field(
        default=0.01, description="noise of the deck heave the recovery manager's forecasts "
                                  "read (a ship's motion sensor)")


class TranslationalConfig(_Model):
    """Auxiliary systems (23)-(24) and control (28)."""

    alpha: Gain = 4.5
    k_alpha: Gain = 1.5
    k_beta: Gain = 2.0
    k_m: Gain = 1.0
    k_n: Gain = 1.0
    k_gamma: Gain = 95.0
    l1: Gain = 10.0
    l2: Gain = 22.0
    command_compensation: bool = Field(
        default=False,
        description="(23) also takes U_con - U, the safety filter's and the limits' correction, "
        "so zeta1 follows what the helicopter is really asked to do and D_hat does not learn "
        "the correction as a disturbance (false: (23) as printed)",
    )


class EstimatorConfig(_Model):
    """Chebyshev neural network (29)-(33) and its update law (30)."""

    chi: Gain = 100.0
    sigma: span(0.0, 1e4) = 0.028
    theta_d: vec(0.0, 100.0, above=True) = Field(default=[1.2, 1.2, 1.2],
                                                  description="Theta_D (m/s^2): the bound of D_hat")
    freeze_rule: bool = Field(
        default=False, description="literal freeze branch of (30) (docs/paper-corrections.md §6)"
    )
    zeta1_scale_m: span(1e-6, 1e6) = Field(
        default=1.0, description="Phi takes zeta1 / zeta1_scale_m (1: unscaled, as the paper)"
    )
    zeta2_scale_m: span(1e-6, 1e6) = Field(
        default=1.0, description="Phi takes zeta2 / zeta2_scale_m (1: unscaled, as the paper)"
    )
    bounded_inputs: bool = Field(
        default=False,
        description="Phi takes tanh(zeta / scale): inputs inside [-1, 1], the Chebyshev domain",
    )
    full_rate_height_m: span(0.01, 1000.0, above=True) | None = Field(
        default=None,
        description="the update law (30) at the rate chi up to this feature height (m), and "
                    "above it at chi (full_rate_height_m / height)^2: a camera's features are "
                    "noisier the higher it is (for the rendered marker the height's error grows "
                    "with its square), and at chi the estimator learns that noise (null: chi at "
                    "every height, as (30))")
    height_time_constant_s: span(0.0, 100.0, above=True) = Field(
        default=0.5,
        description="with full_rate_height_m: the time constant (s) of the low-pass of the "
                    "feature height that sets the rate")

    @model_validator(mode="after")
    def _rate_with_freeze_rule(self) -> EstimatorConfig:
        if self.full_rate_height_m is not None and self.freeze_rule:
            raise ValueError("full_rate_height_m: not with freeze_rule "
                             "(the literal rule of (30) holds rows of W_hat at chi)")
        return self



class AttitudeConfig(_Model):
    """Command filter (49), attitude control (52) and adaptive law (53)."""

    filter_damping: Gain = Field(default=25.0, description="lambda_n of (49)")
    filter_frequency_radps: Gain = Field(default=1.5, description="omega_n of (49)")
    beta: Gain = 0.3
    gamma: Gain = 1.5
    k_s: Gain = 25.0
    k_d: Gain = 0.85
    varpi: Gain = 0.01
    track_filtered_command: bool = Field(
        default=False,
        description="track the filter output X1 (whose rates X2, X2_dot feed (47)-(48)) instead "
                    "of the raw Q_c of (46)",
    )
    filter_acceleration_limit: span(0.0, 1e6, above=True) | None = Field(
        default=None,
        description="bound (1/s^2) on each component of X2_dot of the command filter (49): "
        "Omega_c_dot of (48), whose feed-forward J R_e Omega_c_dot in (52) is most of the torque "
        "demand when Q_c moves fast, stays within about 4 times it (best with "
        "track_filtered_command, so that the error is taken from X1); none: unlimited (49)",
    )
    yaw_command: Literal["zero", "align_sensor"] = Field(
        default="zero",
        description="zero: the attitude (46) with zero yaw; align_sensor: with a rectangular "
        "body-fixed sensor, (46) turned about its thrust axis to the yaw of the target's edges "
        "(from the derotated image, modulo 90 deg), so that its diagonal does not lie on the "
        "sensor's short side; zero yaw with any other camera",
    )
    yaw_align_depths_m: vec(0.0, 100.0, size=2) = Field(
        default=[1.0, 0.5],
        description="align_sensor: the yaw command goes linearly from zero at the feature "
        "depth q_z = first (m) to the target's at q_z = second (m): far from the deck the "
        "target is small and off-centre, and turning it there would put its line of sight on "
        "the short side; first > second",
    )


class ObserverConfig(_Model):
    """Velocity observer (65)."""

    lambda1: Gain = 15.0
    lambda2: Gain = 15.0
    filtered_features: bool = Field(
        default=True,
        description="feed the observer the low-passed features when the feature filter is on "
                    "(false: the measured ones)",
    )
    measured_thrust_direction: bool = Field(
        default=False,
        description="model input (T/m) R(Q_measured) e3 instead of U_con, which assumes R = R_c",
    )
    models_feature_filter: bool = Field(
        default=False,
        description="with the feature low-pass on: the observer has the low-pass in its model "
        "(poles -lambda1 +- 1j and -1/tau) instead of reading its lagged output as q; needs "
        "camera.feature_filter_time_constant_s > 0 and filtered_features, else (65) is used",
    )


class SafetyConfig(_Model):
    """Visibility safety filter (60)-(66)."""

    enabled: bool = True
    k1: Gain = 10.0
    k2: Gain = 10.0
    margin_m: span(0.0, 0.1) = Field(
        default=0.0,
        description="the filter keeps points inside iota - margin (tightened barrier); smaller "
                    "than the field of view (camera.fov_radius_m, or the smaller half-width of a "
                    "rectangular sensor)",
    )
    rows: Literal["worst_point", "every_point", "commanded_attitude"] = Field(
        default="worst_point",
        description="worst_point: (66) with the row of the worst point, a projection (Remark 5); "
        "every_point: one row per point (two per point for a rectangular sensor) in a QP, with "
        "the thrust and tilt limits as hard rows when limits.limit_command is on; "
        "commanded_attitude (body-fixed camera only): the rows of every point on the image the "
        "camera will see at the attitude R_c(U) of (46) that U commands (vision/strapdown.py, "
        "(C1)-(C3)), linearised at U, in the same QP",
    )
    angle_margin_deg: Annotated[float, Field(ge=0.0, lt=30.0)] = Field(
        default=0.0,
        description="commanded_attitude: the rows keep every point this far inside the field "
        "of view (deg, seen from the camera) at the commanded attitude: room for the attitude "
        "loop's lag and overshoot behind R_c",
    )
    preview_s: Annotated[float, Field(ge=0.0, le=1.0)] = Field(
        default=0.0,
        description="commanded_attitude: the rows see each point where the observer's V_a_hat "
        "carries it in this time (s), p - preview_s V_a_hat, about the attitude loop's "
        "settling time (0: where it is)",
    )
    slack_weight: span(1e-6, 1e12) = Field(
        default=1e4,
        description="every_point: weight of the barrier slack s^2 (s in m/s^2) against "
        "||U_con - U||^2 when the rows cannot all hold; the slack is exactly 0 when they can",
    )
    slack: Literal["per_row", "shared"] = Field(
        default="per_row",
        description="every_point, rows that cannot all hold: each barrier row relaxed by its own "
        "slack (per_row) or all by one (shared, which trades a binding row for others)",
    )
    nominal_length: bool = Field(
        default=False,
        description="commanded_attitude: the barriers depend on the direction of U only, so "
        "U_con is taken along the direction the QP found at the length closest to U, "
        "k = U . U_con / ||U_con||^2 of U_con (k at most 1; U_con kept where k <= 0), "
        "instead of the length the rows linearised at U leave (which adds about "
        "||U_con - U||^2 / (2 ||U||) of thrust where the filter turns U; false: the QP's "
        "U_con)",
    )


class LimitsConfig(_Model):
    """Actuator-aware limits on the command the safety filter passes on."""

    limit_command: bool = Field(
        default=False,
        description="clip the filtered U to the thrust limit and max_tilt_deg, keeping U_z",
    )
    max_tilt_deg: Annotated[float, Field(gt=0, lt=90)] = 35.0
    polytope_azimuths: Annotated[int, Field(ge=3, le=64)] = Field(
        default=16,
        description="safety.rows = every_point: azimuth facets of the polyhedron inside the "
        "thrust ball and tilt cone (16 keeps 98.4 % of the thrust and 34.5 of 35 deg)",
    )
    polytope_elevations: Annotated[int, Field(ge=1, le=8)] = Field(
        default=2, description="elevation bands of the polyhedron's thrust facets")


class DescentConfig(_Model):
    """Gated final descent: the height set-point q_d,z starts at the initial height and comes down
    only while the horizontal feature error is small, to z* - overshoot_m (contact)."""

    enabled: bool = False
    gate_min_m: span(0.0, 10.0, above=True) = Field(
        default=0.03, description="alignment needed near the deck")
    gate_slope: span(0.0, 100.0, above=True) = Field(
        default=0.4, description="alignment allowed per metre of height (m/m)")
    rate_min_mps: span(0.0, 10.0, above=True) = Field(default=0.15,
                                                      description="touchdown descent rate")
    rate_max_mps: span(0.0, 20.0, above=True) = 0.6
    rate_gain: span(0.0, 100.0, above=True) = Field(
        default=0.5, description="1/s: rate per metre of height")
    overshoot_m: span(0.0, 10.0) = 0.15
    commit_height_m: span(0.0, 100.0) = Field(
        default=0.0,
        description="m: once the set-point is this close above z* (q_d,z - z* <= commit), the "
        "gate no longer holds the descent and it goes on to contact at the gate-free rate "
        "(0: the gate holds to the end)",
    )
    feed_forward: bool = Field(
        default=False,
        description="add the set-point's acceleration q_d,z_ddot to U (else D_hat has to learn "
        "it as a disturbance)",
    )


class ControllerConfig(_Model):
    translational: TranslationalConfig = TranslationalConfig()
    estimator: EstimatorConfig = EstimatorConfig()
    attitude: AttitudeConfig = AttitudeConfig()
    observer: ObserverConfig = ObserverConfig()
    safety: SafetyConfig = SafetyConfig()
    limits: LimitsConfig = LimitsConfig()
    descent: DescentConfig = DescentConfig()


class PredictionConfig(_Model):
    """Ship-motion predictor and landing-window rule (16)-(21), docs/paper-corrections.md §5."""

    sample_period_s: span(0.0, 10.0, above=True) = 0.1
    first_prediction_s: span(0.0, 1e5) = 80.0
    prediction_interval_s: span(0.0, 1e4, above=True) = 5.0
    horizon_s: span(0.0, 1e4, above=True) = 10.0
    roll_threshold_deg: span(0.0, 90.0, above=True) = 1.0
    pitch_threshold_deg: span(0.0, 90.0, above=True) = 1.0
    heave_rate_threshold_mps: span(0.0, 100.0, above=True) | None = Field(
        default=None, description="also limit the deck's mean |heave rate| in the window (a "
                                  "spectral or recorded ship); unset: roll and pitch only, (21)")
    search_limit_s: span(0.0, 1e5, above=True) = Field(
        default=150.0,
        description="last prediction time (s): past the paper's 130 s for B; each cycle costs "
                    "O((t/Ts)^3) with the history from t = 0 (B without noise: 0.7 s to 150 s, "
                    "5 s to 300 s)",
    )
    criterion: Literal["aic", "paper"] = "aic"
    attitude_source: Literal["sensor", "image"] = Field(
        default="sensor",
        description="roll and pitch samples the predictor fits. sensor: the ship's motion "
                    "sensor (the truth plus noise.attitude_amplitude_rad). image: the deck "
                    "attitude from a rendered frame at every sample, Remark 2 (the vision extra, "
                    "OpenCV; not camera.perception = rendered): the helicopter holds station at "
                    "helicopter.initial_position_m over the deck, which must be in view "
                    "(shipland/perception/deck_attitude.py)",
    )

    @model_validator(mode="after")
    def _whole_samples(self) -> PredictionConfig:
        ts = self.sample_period_s
        for name in ("horizon_s", "prediction_interval_s", "first_prediction_s"):
            value = getattr(self, name)
            if whole_steps(value, ts) is None:
                raise ValueError(f"{name}: must be a whole number of sample periods "
                                 f"sample_period_s = {ts:g} s (got {value:g} s)")
        first = whole_steps(self.first_prediction_s, ts) or 0
        need = minimum_samples(max(default_max_order(first), 1))
        if first < need:
            raise ValueError(
                f"first_prediction_s: the first prediction has {first} samples of "
                f"sample_period_s = {ts:g} s; the AR fit needs at least {need} "
                f"(first_prediction_s >= {need * ts:g} s)")
        largest = math.floor(self.search_limit_s / ts + 1e-9)
        if default_max_order(largest) > MAX_SCAN_ORDER:
            raise ValueError(
                f"search_limit_s: a prediction at {self.search_limit_s:g} s with "
                f"sample_period_s = {ts:g} s scans AR orders up to {default_max_order(largest)}"
                f", more than the {MAX_SCAN_ORDER} allowed (time grows with the cube of the "
                f"order); keep search_limit_s / sample_period_s <= {3 * MAX_SCAN_ORDER + 2}")
        return self


class TouchdownConfig(_Model):
    """Safe-touchdown limits: a contact that breaks any of them is ``unsafe_touchdown``
    (``shipland.sim.metrics.touchdown_verdict``), whatever the profile. Judged relative to the
    deck: the gear's velocity against the deck's point under it, the deck's inclination, the
    distance from the landing spot in the deck's plane. The paper's precise goals (5 cm, 0.5 m/s)
    are a second tier (the touchdown goal of ``goal_verdicts``)."""

    enabled: bool = Field(
        default=True,
        description="judge a touchdown by these limits; false: by its contact on the flight "
                    "deck alone, as the paper's Scenarios A and B are judged (its precise goals "
                    "then judge the touchdown; contact.safe is null)")
    max_vertical_speed_mps: span(0.0, 20.0, above=True) = Field(
        default=1.0,
        description="relative speed of the gear into the deck along its normal: less than "
                    "half the 2.5 m/s of the limit drop test of small rotorcraft's landing "
                    "gear (14 CFR 27.725, 13 in), for a small helicopter's skids")
    max_lateral_speed_mps: span(0.0, 20.0, above=True) = Field(
        default=1.0, description="relative speed of the gear across the deck's normal "
                                 "(sliding, the gear catching the grid)")
    max_deck_inclination_deg: span(0.0, 45.0, above=True) = Field(
        default=3.0, description="angle of the deck's normal from the vertical at contact "
                                 "(deck slope, as deck-motion limits give it in roll and "
                                 "pitch)")
    max_distance_m: span(0.0, 100.0, above=True) = Field(
        default=0.5, description="gear from the landing spot in the deck plane: within a "
                                 "deck-lock grid of this radius")


class QuiescentRuleConfig(_Model):
    """``recovery.rule = "quiescent"``: an energy index of the forecast deck motion,
    ``(roll / roll_deg)^2 + (pitch / pitch_deg)^2 + (heave rate / heave_rate_mps)^2``, at most 1
    over the whole window (the Landing Period Designator's idea: a quiescent period that lasts
    the descent)."""

    roll_deg: span(0.0, 45.0, above=True) = 2.0
    pitch_deg: span(0.0, 45.0, above=True) = 2.0
    heave_rate_mps: span(0.0, 20.0, above=True) = 0.6
    window_s: span(0.0, 60.0, above=True) = Field(
        default=10.0, description="the forecast window the index must stay within (about the "
                                  "descent from the hover height, s)")


class ReachabilityRuleConfig(_Model):
    """``recovery.rule = "reachability"``: the descent flown on the forecast deck heave by a
    model of the helicopter's height loop with its thrust envelope (the rotor's limit less the
    estimated disturbance); it passes when the modelled gear meets the deck within the window
    at most ``touchdown_speed_mps`` into it with the deck's inclination within ``touchdown``'s
    limit (``shipland.control.recovery``)."""

    touchdown_speed_mps: span(0.0, 20.0, above=True) = Field(
        default=0.5, description="largest modelled relative vertical speed at contact that "
                                 "passes (the precise goal's 0.5 m/s, inside the 1.0 m/s "
                                 "limit)")
    inclination_margin_deg: span(0.0, 45.0) = Field(
        default=1.5, description="the forecast deck inclination about the modelled contact "
                                 "must stay this far inside touchdown.max_deck_inclination_deg "
                                 "(1.0 let 1 of 100 SS5 landings of tuning master seed 3 meet "
                                 "a deck inclined 3.2 deg, forecast 1.5-2 deg)")
    abort_speed_mps: span(0.0, 20.0, above=True) = Field(
        default=0.8, description="a descent under way is waved off when the modelled "
                                 "touchdown from where it is would meet the deck faster")
    abort_inclination_margin_deg: span(0.0, 45.0) = Field(
        default=0.5, description="a descent under way is waved off when the forecast deck "
                                 "inclination about its modelled touchdown comes this close "
                                 "to touchdown.max_deck_inclination_deg (0, at the limit, let "
                                 "1 of 200 SS4 landings of tuning master seed 5 meet a deck "
                                 "inclined 3.26 deg, forecast 1.44 deg 6 s before; 0.5: none)")
    thrust_reserve: Annotated[float, Field(ge=0.0, lt=1.0)] = Field(
        default=0.10, description="share of the rotor's thrust limit kept out of the envelope "
                                  "(turbulence, the attitude loop): the 10 % margin of the "
                                  "goals (0.05 let 1 of 100 SS4 descents of tuning master seed "
                                  "3 meet the deck at 1.1 m/s with the thrust at its limit)")
    loop_frequency_radps: span(0.0, 100.0, above=True) = Field(
        default=2.0, description="natural frequency of the model's relative-height loop")
    loop_damping: span(0.0, 10.0, above=True) = 0.9
    timing_margin_s: span(0.0, 10.0) = Field(
        default=1.0, description="the forecast deck inclination must stay inside its limit "
                                 "this long before and after the modelled contact (half of it "
                                 "for a wave-off's test): the model's contact time is within "
                                 "0.4 s of the loop's (one standard deviation, tuning seeds)")
    late_margin_s: span(0.0, 10.0) = Field(
        default=3.0, description="before a descent, the forecast deck inclination must also "
                                 "stay inside its limit this long after the modelled contact "
                                 "(timing_margin_s before it): the gated descent's last "
                                 "centimetres can take longer than the model's (1 s let 2 of "
                                 "100 SS4 and 2 of 100 SS5 landings of tuning master seed 5 "
                                 "meet a deck beyond 3 deg; 3 s: 1 and 0)")
    abort_late_s: span(0.0, 10.0) = Field(
        default=3.0, description="a descent under way is waved off when the forecast deck "
                                 "inclination breaks abort_inclination_margin_deg from half "
                                 "of timing_margin_s before the modelled contact to this long "
                                 "after it: the gated descent's last decimetres take 2-3 s "
                                 "(0.5 let 1 of 200 SS5 landings of tuning master seed 3 meet "
                                 "a deck inclined 3.18 deg; 3: none)")
    window_s: span(0.0, 60.0, above=True) = Field(
        default=12.0, description="the forecast window the modelled contact must fall in (s)")


class SecuringConfig(_Model):
    """After a landing with the recovery manager: the helicopter on the moving deck for
    ``window_s``, the rotor at flat pitch, held by friction or by a deck lock
    (``shipland.dynamics.securing``: quasi-static loads, no airwake). Judged, not flown: the
    run still ends at contact; ``metrics.json`` gets ``securing``."""

    deck_lock: bool = Field(
        default=False, description="a deck lock (a harpoon in a grid) holds the helicopter "
                                   "once its gear is on the deck, with up to lock_force_n")
    window_s: span(0.0, 600.0, above=True) = Field(
        default=10.0, description="time on the deck after contact over which the loads are "
                                  "judged (s)")
    friction: span(0.0, 5.0, above=True) = Field(
        default=0.5, description="friction coefficient of the gear on the deck (a modelling "
                                 "value for skids on non-skid deck paint)")
    cg_height_m: span(0.0, 10.0, above=True) = Field(
        default=0.3, description="height of the centre of mass above the deck on the gear")
    gear_half_track_m: span(0.0, 10.0, above=True) = Field(
        default=0.2, description="from the centre of mass to the gear's edge it tips about")
    lock_force_n: span(0.0, 1e6, above=True) = Field(
        default=200.0, description="the most the deck lock pulls the helicopter into the "
                                   "deck (N; about 3 times the weight of the 7.4 kg airframe)")
    sample_rate_hz: span(0.0, 1e4, above=True) = Field(
        default=100.0, description="samples a second of the deck's motion over the window")


class RecoveryConfig(_Model):
    """The recovery manager (``shipland.control.recovery_block``): approach, station-keeping at a
    hover height over the landing spot, waiting for an opportunity its rule finds in the deck's
    forecast, descent, touchdown; or a wave-off back to the hover height and another try, until
    ``max_wait_s`` after arrival (then ``no_safe_window``). Off (the default of both profiles),
    the loop is the one without it, bit for bit."""

    enabled: bool = False
    rule: Literal["paper", "quiescent", "reachability", "hold"] = Field(
        default="reachability",
        description="when to descend: paper, rule (21) on the forecast roll and pitch over "
                    "prediction.horizon_s with prediction's thresholds; quiescent, an energy "
                    "index over the forecast window (recovery.quiescent); reachability, a "
                    "descent the thrust envelope can fly to a touchdown within the limits "
                    "(recovery.reachability); hold, never: station-keeping alone (the hover's "
                    "thrust margin, scripts/thrust_margin.py)")
    predictor: Literal["paper", "decimated", "model"] = Field(
        default="model",
        description="the deck forecast the rule reads: paper, the AR(AIC) of (16)-(20) on the "
                    "last 80 s; decimated, the same AR on 300 s decimated 5 times; model, the "
                    "linear predictor of the ship's response model (the scenario's wave "
                    "spectrum through the RAOs; shipland.prediction.model)")
    rate_hz: span(0.0, 1000.0, above=True) = Field(
        default=10.0, description="rate of the manager's decisions (its discrete update)")
    forecast_interval_s: span(0.0, 60.0, above=True) = Field(
        default=1.0, description="the deck forecast is made again this often (s)")
    horizon_s: span(0.0, 60.0, above=True) = Field(
        default=15.0, description="length of each forecast (s); at least every rule's window")
    hover_height_m: span(0.0, 50.0, above=True) = Field(
        default=2.0, description="gear height above the deck of the station-keeping hover "
                                 "(hold = inertial: above the highest deck of the forecast)")
    hold: Literal["deck", "inertial"] = Field(
        default="deck",
        description="how the hover holds its height: deck, hover_height_m above the deck, "
                    "following its heave; inertial, still in the air at hover_height_m above "
                    "the highest deck the last forecast shows over horizon_s (the set-point "
                    "moves with the forecast heave, so the rotor's thrust is not spent "
                    "following the deck)")
    max_hover_height_m: Annotated[float | None, Field(gt=0.0, le=100.0)] = Field(
        default=None,
        description="the highest gear height above the deck of the inertial hold: over a "
                    "deep trough it follows the deck down to it, so that the marker stays "
                    "within the camera's range (null: no limit with the ideal camera; with "
                    "camera.perception = rendered, the height at which the marker's side is "
                    "three times the least the detector finds: 3.7 m for the 0.2 m marker at "
                    "457 px)")
    max_wait_s: span(0.0, 3000.0, above=True) = Field(
        default=600.0, description="time from arrival (tau = 0) after which no descent starts: "
                                   "the run ends as no_safe_window. The landing phase lasts "
                                   "max_wait_s + final_s (simulation.duration_s is not used); "
                                   "arrival is simulation.t0_s, or prediction."
                                   "first_prediction_s when it is unset")
    final_s: span(0.0, 600.0, above=True) = Field(
        default=60.0, description="time after max_wait_s for a descent under way to end")
    log_period_s: Annotated[float | None, Field(gt=0, le=3600)] = Field(
        default=0.01, description="log stride of a run with the manager where "
                                  "simulation.log_period_s is unset (null: every step; a "
                                  "10-minute run at 1 ms logs 660 000 rows of 1.3 kB)")
    align_tolerance_m: span(0.0, 10.0, above=True) = Field(
        default=0.15, description="horizontal feature error |q_x, q_y| of station-keeping")
    height_tolerance_m: span(0.0, 10.0, above=True) = Field(
        default=0.3, description="height error of station-keeping and of a wave-off's climb")
    settle_s: span(0.0, 600.0) = Field(
        default=3.0, description="time on station (aligned, at the hover height) before the "
                                 "wait for an opportunity starts")
    retry_delay_s: span(0.0, 600.0) = Field(
        default=5.0, description="after a wave-off, time back on station before another try")
    climb_rate_mps: span(0.0, 20.0, above=True) = Field(
        default=1.0, description="rate of the height set-point's climb in a wave-off")
    commit_height_m: span(0.0, 50.0) = Field(
        default=0.15, description="below this gear height the descent is committed: no abort "
                                  "(0.3 let 1 of 200 SS5 landings of tuning master seed 2027 "
                                  "meet a deck inclined 3.34 deg, rolling through 2.4 deg at "
                                  "0.18 m; 0.15: none)")
    saturation_abort_s: span(0.0, 60.0, above=True) = Field(
        default=0.3, description="the thrust demand at the rotor's limit this long in the "
                                 "descent aborts it (the thrust margin is spent)")
    target_lost_abort_s: span(0.0, 60.0, above=True) = Field(
        default=0.2, description="a target point out of the view (h < 0) or a rendered "
                                 "camera's wave-off this long in the descent aborts it")
    target_lost_timeout_s: span(0.0, 3600.0, above=True) = Field(
        default=30.0, description="the target lost this long ends the run as target_lost")
    aborts: bool = Field(
        default=True, description="wave off a descent under way (a predicted touchdown beyond "
                                  "the limits, the thrust margin spent, the target lost); "
                                  "false: a descent once started goes on to contact")
    disturbance_time_constant_s: span(0.0, 600.0, above=True) = Field(
        default=8.0, description="low-pass of D_hat that estimates the steady disturbance of "
                                 "the thrust envelope (the deck's acceleration averages out)")
    quiescent: QuiescentRuleConfig = QuiescentRuleConfig()
    reachability: ReachabilityRuleConfig = ReachabilityRuleConfig()
    securing: SecuringConfig = SecuringConfig()


class ScenarioConfig(_Model):
    """A whole landing scenario."""

    name: str = "custom"
    description: str = ""
    simulation: SimulationConfig = SimulationConfig()
    helicopter: HelicopterConfig = HelicopterConfig()
    camera: CameraConfig = CameraConfig()
    target: TargetConfig = TargetConfig()
    ship: ShipConfig = ShipConfig()
    disturbance: DisturbanceConfig = DisturbanceConfig()
    noise: NoiseConfig = NoiseConfig()
    controller: ControllerConfig = ControllerConfig()
    prediction: PredictionConfig = PredictionConfig()
    touchdown: TouchdownConfig = TouchdownConfig()
    recovery: RecoveryConfig = RecoveryConfig()

    @model_validator(mode="after")
    def _consistent_sections(self) -> ScenarioConfig:
        cam, dt = self.camera, self.simulation.dt_s
        rectangle = cam.model == "strapdown" and cam.fov_shape == "rectangle"
        view_m, view_name = ((min(cam.fov_half_widths_m), "camera.fov_half_widths_m")
                             if rectangle else (cam.fov_radius_m, "camera.fov_radius_m"))
        margin = self.controller.safety.margin_m
        start_m, full_m = self.controller.attitude.yaw_align_depths_m
        if not start_m > full_m:
            raise ValueError(f"controller.attitude.yaw_align_depths_m: the yaw starts turning at "
                             f"a larger depth than where it ends (got {start_m:g}, {full_m:g})")
        if self.controller.safety.rows == "commanded_attitude" and cam.model != "strapdown":
            raise ValueError("controller.safety.rows: commanded_attitude needs a body-fixed "
                             "camera (camera.model = strapdown); the gimbal's image does not "
                             "turn with the body")
        if margin >= view_m:
            raise ValueError(f"controller.safety.margin_m: the barrier margin ({margin:g} m) must "
                             f"be smaller than the field of view {view_name} ({view_m:g} m)")
        if cam.frame_rate_hz is not None and cam.frame_rate_hz * dt > 1.0 + 1e-9:
            raise ValueError(f"camera.frame_rate_hz: {cam.frame_rate_hz:g} Hz is more than one "
                             f"frame a step of simulation.dt_s = {dt:g} s")
        if (self.prediction.heave_rate_threshold_mps is not None
                and self.ship.model == "sinusoids"):
            raise ValueError("prediction.heave_rate_threshold_mps: needs ship.model = spectral "
                             "or recorded (the sinusoids of Section V move the deck in "
                             "landing-phase time, so it has no heave rate before t0)")
        if cam.perception == "rendered" and cam.frame_rate_hz is None:
            raise ValueError("camera.frame_rate_hz: rendered perception needs a frame rate "
                             "(a camera's, e.g. 30)")
        if cam.perception == "rendered":
            width, height, _ = cam.rendered_image_px()
            if max(width, height) > MAX_IMAGE_PX:
                raise ValueError(
                    f"camera.rendered.focal_length_px: the body-fixed camera's field of view at "
                    f"{cam.rendered_focal_length_px():g} px is a {width} x {height} px image, "
                    f"more than {MAX_IMAGE_PX} px a side; lower it")
        blackout = cam.rendered.blackout
        if blackout is not None and not 0.0 <= blackout[0] < blackout[1]:
            raise ValueError(f"camera.rendered.blackout: needs 0 <= start < end (got "
                             f"{blackout})")
        if cam.latency_s > 0.0 and cam.frame_rate_hz is None:
            raise ValueError("camera.latency_s: a latency needs a frame rate "
                             "(camera.frame_rate_hz)")
        if cam.latency_s >= self.simulation.duration_s:
            raise ValueError(f"camera.latency_s: {cam.latency_s:g} s is not shorter than "
                             f"simulation.duration_s = {self.simulation.duration_s:g} s")
        rec = self.recovery
        if rec.enabled:
            if self.ship.model == "sinusoids":
                raise ValueError("recovery.enabled: the manager forecasts a spectral or recorded "
                                 "deck (ship.model = spectral or recorded); the sinusoids of "
                                 "Section V move the deck in landing-phase time")
            if rec.predictor == "model" and self.ship.model != "spectral":
                raise ValueError("recovery.predictor: model needs ship.model = spectral (the "
                                 "wave spectrum of its response model); for a recorded deck "
                                 "set recovery.predictor = decimated or paper")
            if (rec.log_period_s is not None and self.simulation.log_period_s is None
                    and whole_steps(rec.log_period_s, dt) is None):
                raise ValueError(f"recovery.log_period_s: must be a whole number of steps "
                                 f"dt_s = {dt:g} s (got {rec.log_period_s:g} s)")
            window = {"paper": self.prediction.horizon_s,
                      "quiescent": rec.quiescent.window_s,
                      "reachability": rec.reachability.window_s, "hold": 0.0}[rec.rule]
            if rec.horizon_s < window:
                raise ValueError(f"recovery.horizon_s: the forecast ({rec.horizon_s:g} s) is "
                                 f"shorter than the window of rule {rec.rule!r} ({window:g} s)")
        tau = cam.feature_filter_time_constant_s
        if 0.0 < tau < dt:
            raise ValueError(f"camera.feature_filter_time_constant_s: {tau:g} s is shorter than "
                             f"the step simulation.dt_s = {dt:g} s (0 turns the filter off)")
        return self
