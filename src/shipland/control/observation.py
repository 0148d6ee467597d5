"""What a controller of one's own observes and commands, declared once: the observation's and the
commands' layouts (name, size, unit, description), read by the controller block
(:mod:`shipland.control.user_block`), the Python interface (:mod:`shipland.control.interface`),
the World and the Gymnasium environment.

The observation is one flat float64 vector: first what a flight computer has (the image
features, the IMU, the predictor's window and deck forecast, the time), then the ground truth,
every field of which is named ``truth_*`` (for research: a controller that reads it is told
more than its sensors could tell it). Frames: inertial axes are NED (z down), body axes
forward-right-down, quaternions scalar first (body to inertial).
"""

from __future__ import annotations

from typing import NamedTuple

from shipland.framework.fields import Field

#: What the controller observes at each of its samples, in order.
OBSERVATION_FIELDS: tuple[Field, ...] = (
    Field("time", 1, "s", "landing-phase time tau = t - t0"),
    Field("features", 3, "m", "measured image features q (14) on the virtual plane, noise "
                             "included; with a sampled camera the frame in use"),
    Field("image_u", 4, "m", "u of the four target points the camera sees: the virtual plane "
                            "(gimbal) or the camera's image (body-fixed); with the rendered "
                            "camera the detector's corners, undistorted"),
    Field("image_n", 4, "m", "n of the four target points, as image_u"),
    Field("detected", 1, "1", "1 when the frame in use holds a detection (0: a rendered "
                              "camera's blind frame, features then the last ones seen)"),
    Field("attitude", 4, "1", "measured attitude quaternion (noise on roll, pitch, yaw)"),
    Field("body_rates", 3, "rad/s", "gyro: angular velocity, body axes"),
    Field("specific_force", 3, "m/s^2", "accelerometer: thrust and aerodynamic force per "
                                        "unit mass, body axes (hover: about -g along z)"),
    Field("thrust", 1, "N", "rotor thrust applied at the last evaluation (after its limit)"),
    Field("window", 2, "s", "predicted landing window [start, end] in landing-phase time "
                            "(NaN: t0 fixed, no prediction)"),
    Field("deck_forecast", 2, "rad", "predicted deck roll and pitch at this time, from the "
                                     "forecast that chose t0 (NaN outside it)"),
    Field("truth_position", 3, "m", "helicopter position, inertial NED"),
    Field("truth_velocity", 3, "m/s", "helicopter velocity, inertial"),
    Field("truth_attitude", 4, "1", "true attitude quaternion"),
    Field("truth_deck_position", 3, "m", "deck centre (landing point), inertial"),
    Field("truth_deck_velocity", 3, "m/s", "deck-centre velocity, inertial"),
    Field("truth_deck_euler", 3, "rad", "ship roll, pitch, yaw"),
    Field("truth_features", 3, "m", "true image features q (14), no noise"),
)


def _layout(fields: tuple[Field, ...]) -> tuple[dict[str, slice], int]:
    out, start = {}, 0
    for f in fields:
        out[f.name] = slice(start, start + f.size)
        start += f.size
    return out, start


OBSERVATION_SLICES, OBSERVATION_SIZE = _layout(OBSERVATION_FIELDS)
#: Fields a flight computer has (the rest is ground truth).
MEASURED_FIELDS = tuple(f.name for f in OBSERVATION_FIELDS if not f.name.startswith("truth_"))
MEASURED_SIZE = OBSERVATION_SLICES["truth_position"].start


class ObservationIndex(NamedTuple):
    """The first index of each observation field in the vector (for numba controllers, which
    read ``observation[OBS.features + 2]``; a global of this tuple is a compile-time
    constant)."""

    time: int
    features: int
    image_u: int
    image_n: int
    detected: int
    attitude: int
    body_rates: int
    specific_force: int
    thrust: int
    window: int
    deck_forecast: int
    truth_position: int
    truth_velocity: int
    truth_attitude: int
    truth_deck_position: int
    truth_deck_velocity: int
    truth_deck_euler: int
    truth_features: int


OBS = ObservationIndex(*(OBSERVATION_SLICES[name].start for name in ObservationIndex._fields))

#: The commands a controller may give (``controller.command``), each four numbers.
THRUST_TORQUE = "thrust_torque"
THRUST_ATTITUDE = "thrust_attitude"
COMMAND_KINDS = (THRUST_TORQUE, THRUST_ATTITUDE)
COMMAND_FIELDS: dict[str, tuple[Field, ...]] = {
    THRUST_TORQUE: (Field("thrust", 1, "N", "rotor thrust, along the body -z axis"),
                    Field("torque", 3, "N m", "body torques about x, y, z")),
    THRUST_ATTITUDE: (Field("thrust", 1, "N", "rotor thrust, along the body -z axis"),
                      Field("attitude", 3, "rad", "commanded roll, pitch, yaw (ZYX Euler "
                                                  "angles), tracked by the built-in attitude "
                                                  "loop (46)-(53)")),
}
COMMAND_SIZE = 4
