"""A controller of one's own: the interface, its observation and its command, and how one is
loaded from ``module:Class`` or a ``.py`` file.

A controller is an object with

``rate_hz`` (float)
    Its sampling rate (Hz); the loop samples it at the first step at or after each ``j /
    rate_hz`` and holds its command in between (zero-order hold).
``command`` (str)
    ``"thrust_torque"``: thrust (N) and body torques (N m); or ``"thrust_attitude"``: thrust
    (N) and roll, pitch, yaw (rad), which the built-in attitude loop (46)-(53) tracks.
``reset(config, seed)``
    Called before each run with the validated scenario (:class:`~shipland.config.
    ScenarioConfig`) and the run's seed (``simulation.seed``).
``__call__(observation) -> command``
    In Python: the command (four numbers) for an :class:`Observation`. Or, compiled: a
    class attribute ``control``, a module-level numba function ``control(observation,
    memory, command)`` that writes the command into ``command`` (4,) from the observation's
    vector (``observation[OBS.features]``, :data:`~shipland.control.observation.OBS`) and
    keeps what it needs in ``memory`` (``memory_size`` float64 values, from the array
    ``reset`` returns, zeros if it returns None); it runs inside the compiled loop.

The plant's limits apply to a controller's command as to the built-in one. A controller that
raises, returns a command that is not finite or not of four numbers ends the run with a
:class:`ControllerError` that names it (one line, exit status 2 on the command line; a failed
row in a campaign).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import math
import sys
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from shipland.config.loader import ConfigError
from shipland.control.observation import (
    COMMAND_KINDS,
    COMMAND_SIZE,
    OBSERVATION_FIELDS,
    OBSERVATION_SIZE,
    OBSERVATION_SLICES,
    THRUST_TORQUE,
)
from shipland.control.user_block import ControllerPlan


class ControllerError(ConfigError):
    """A controller of one's own failed: it could not be loaded, raised, or gave a command that
    is not four finite numbers (the message, one line, names it)."""


@runtime_checkable
class Controller(Protocol):
    """What a controller of one's own has (module docstring)."""

    rate_hz: float
    command: str

    def reset(self, config: Any, seed: int) -> Any:
        """Prepare for a run of the scenario ``config`` with the noise seed ``seed``."""

    def __call__(self, observation: Observation) -> Any:
        """The command (four numbers) for ``observation``."""


class Observation:
    """The observation a controller is given (:data:`~shipland.control.observation.
    OBSERVATION_FIELDS`): ``vector`` (float64, shape ``(OBSERVATION_SIZE,)``) and a read-only
    view of each field by name (``obs.features``, ``obs.truth_position``; one-value fields as
    floats: ``obs.time``). The same object is refilled at every sample: copy what is kept."""

    __slots__ = ("vector",)

    def __init__(self, vector: np.ndarray | None = None) -> None:
        self.vector = np.zeros(OBSERVATION_SIZE) if vector is None else vector

    def as_dict(self) -> dict[str, np.ndarray]:
        """Every field by name, copied."""
        return {f.name: self.vector[OBSERVATION_SLICES[f.name]].copy()
                for f in OBSERVATION_FIELDS}

    def __repr__(self) -> str:
        return (f"Observation(time={self.vector[0]:.4f} s, features="
                f"{np.array2string(self.vector[1:4], precision=4)})")


def _field_property(name: str, where: slice, size: int) -> property:
    if size == 1:
        index = where.start
        return property(lambda self: float(self.vector[index]), doc=name)

    def view(self):
        out = self.vector[where]
        out.flags.writeable = False
        return out

    return property(view, doc=name)


for _f in OBSERVATION_FIELDS:
    setattr(Observation, _f.name, _field_property(_f.name, OBSERVATION_SLICES[_f.name], _f.size))


# ------------------------------------------------------------------------------- loading

def _file_module(path: Path):
    """The module of a ``.py`` file, imported once per file under a name of its path's digest
    (so that a compiled loop, which imports a controller's functions by module name, finds it
    again)."""
    resolved = path.resolve()
    stem = "".join(c if c.isalnum() else "_" for c in resolved.stem)
    name = f"shipland_user_{stem}_{hashlib.sha256(str(resolved).encode()).hexdigest()[:12]}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, resolved)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def _candidates(module) -> list[str]:
    return [n for n, v in vars(module).items() if inspect.isclass(v)
            and v.__module__ == module.__name__ and hasattr(v, "rate_hz") and not n.startswith("_")]


def load_controller(spec: str) -> Any:
    """The controller named by ``spec``: ``package.module:Class`` (or ``:function``, called with
    no arguments), or ``path/to/file.py`` with ``:Class`` or with the one controller class the
    file defines; a class is instantiated with no arguments.

    Raises
    ------
    ControllerError
        One line naming ``spec``: no such module, file or class, or an error on import.
    """
    text = str(spec).strip()
    where, _, attr = text.rpartition(":") if ":" in text else (text, "", "")
    if where.endswith(".py") or text.endswith(".py"):
        path = Path(where if where.endswith(".py") else text)
        attr = attr if where.endswith(".py") else ""
        if not path.is_file():
            raise ControllerError(f"--controller {text}: no such file {path}")
        try:
            module = _file_module(path)
        except Exception as exc:  # noqa: BLE001 - the user's file: one line naming it
            raise ControllerError(f"--controller {text}: importing {path} raised "
                                  f"{type(exc).__name__}: {exc}") from None
    else:
        if not where or not attr:
            raise ControllerError(f"--controller {text}: give module:Class (e.g. "
                                  "mypackage.control:MyController) or a path to a .py file")
        try:
            module = importlib.import_module(where)
        except ModuleNotFoundError as exc:
            raise ControllerError(f"--controller {text}: no module {exc.name!r} "
                                  "(is it on PYTHONPATH?)") from None
        except Exception as exc:  # noqa: BLE001
            raise ControllerError(f"--controller {text}: importing {where} raised "
                                  f"{type(exc).__name__}: {exc}") from None
    if not attr:
        found = _candidates(module)
        if len(found) != 1:
            which = f"it defines {', '.join(found)}" if found else "it defines none"
            raise ControllerError(f"--controller {text}: name the controller class as "
                                  f"FILE.py:Class ({which} with a rate_hz)")
        attr = found[0]
    target = getattr(module, attr, None)
    if target is None:
        raise ControllerError(f"--controller {text}: {module.__name__} has no {attr!r}")
    try:
        controller = target() if callable(target) and (inspect.isclass(target)
                                                      or not hasattr(target, "rate_hz")) \
            else target
    except Exception as exc:  # noqa: BLE001
        raise ControllerError(f"--controller {text}: {attr}() raised {type(exc).__name__}: "
                              f"{exc}") from None
    check_controller(controller, text)
    return controller


def controller_name(controller: Any) -> str:
    """How errors and outputs name a controller: its class."""
    cls = controller if inspect.isclass(controller) else type(controller)
    module = sys.modules.get(cls.__module__)
    if cls.__module__.startswith("shipland_user_") and getattr(module, "__file__", None):
        return f"{Path(module.__file__).name}:{cls.__qualname__}"  # loaded from its file
    return f"{cls.__module__}.{cls.__qualname__}".removeprefix("__main__.")


def check_controller(controller: Any, name: str | None = None) -> None:
    """Raise :class:`ControllerError` (one line) unless ``controller`` has a usable
    ``rate_hz``, ``command``, ``reset`` and a call or a compiled ``control``."""
    name = name or controller_name(controller)
    rate = getattr(controller, "rate_hz", None)
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not (
            math.isfinite(rate) and rate > 0.0):
        raise ControllerError(f"controller {name}: rate_hz must be a positive number of Hz "
                              f"(got {rate!r})")
    kind = getattr(controller, "command", THRUST_TORQUE)
    if kind not in COMMAND_KINDS:
        raise ControllerError(f"controller {name}: command must be one of "
                              f"{', '.join(COMMAND_KINDS)} (got {kind!r})")
    if not callable(getattr(controller, "reset", None)):
        raise ControllerError(f"controller {name}: it has no reset(config, seed)")
    if compiled_control(controller) is None and not callable(controller):
        raise ControllerError(f"controller {name}: it is neither callable (observation -> "
                              "command) nor has a compiled control function")


def compiled_control(controller: Any):
    """A compiled controller's numba ``control`` function, or None (a controller in Python)."""
    fn = inspect.getattr_static(controller, "control", None)
    if isinstance(fn, staticmethod):
        fn = fn.__func__
    return fn if fn is not None and hasattr(fn, "py_func") else None


def _source_tag(controller: Any, fn) -> str:
    """A digest of the source of the controller's module: an edited controller compiles a
    loop of its own."""
    module = sys.modules.get(getattr(fn.py_func, "__module__", ""), None)
    try:
        text = inspect.getsource(module) if module is not None else ""
    except (OSError, TypeError):
        text = ""
    digest = hashlib.sha256(text.encode())
    digest.update(controller_name(controller).encode())
    return digest.hexdigest()[:16]


def plan_of(controller: Any, cfg: Any) -> ControllerPlan:
    """Reset ``controller`` for a run of ``cfg`` (``reset(cfg, cfg.simulation.seed)``) and say
    how the loop flies it.

    Raises
    ------
    ControllerError
        A rate above one sample a step, a reset that raised, or a compiled controller's
        function whose parameters are not ``(observation, memory, command)``.
    """
    name = controller_name(controller)
    check_controller(controller, name)
    dt = cfg.simulation.dt_s
    if controller.rate_hz * dt > 1.0 + 1e-9:
        raise ControllerError(f"controller {name}: rate_hz = {controller.rate_hz:g} Hz is more "
                              f"than one sample a step of simulation.dt_s = {dt:g} s")
    try:
        memory = controller.reset(cfg, cfg.simulation.seed)
    except Exception as exc:  # noqa: BLE001 - the user's code: one line naming it
        raise ControllerError(f"controller {name}: reset raised {type(exc).__name__}: "
                              f"{exc}") from None
    torque = getattr(controller, "command", THRUST_TORQUE) == THRUST_TORQUE
    fn = compiled_control(controller)
    if fn is None:
        return ControllerPlan(torque, float(controller.rate_hz), name=name)
    params = list(inspect.signature(fn.py_func).parameters)
    if params != ["observation", "memory", "command"]:
        raise ControllerError(f"controller {name}: its compiled control must take "
                              f"(observation, memory, command), not ({', '.join(params)})")
    size = int(getattr(controller, "memory_size", 0))
    mem = np.zeros(size) if memory is None else np.ascontiguousarray(memory, dtype=np.float64)
    if mem.shape != (size,):
        raise ControllerError(f"controller {name}: reset returned memory of shape {mem.shape}, "
                              f"memory_size is {size}")
    return ControllerPlan(torque, float(controller.rate_hz), fn, _source_tag(controller, fn),
                          mem, name)


def checked_command(controller: Any, observation: Observation, out: np.ndarray,
                    name: str) -> None:
    """Call a controller in Python and put its command into ``out`` (4,).

    Raises
    ------
    ControllerError
        It raised, or its command is not four finite numbers (the message names the
        controller, the time and what was wrong).
    """
    try:
        command = controller(observation)
    except Exception as exc:  # noqa: BLE001 - the user's code: one line naming it
        frame = inspect.trace()[-1]
        raise ControllerError(
            f"controller {name} raised {type(exc).__name__}: {exc} at tau = "
            f"{observation.vector[0]:.3f} s [{Path(frame.filename).name}:{frame.lineno}]"
        ) from None
    try:
        value = np.asarray(command, dtype=np.float64)
    except (TypeError, ValueError):
        raise ControllerError(f"controller {name} returned {type(command).__name__}, not four "
                              f"numbers, at tau = {observation.vector[0]:.3f} s") from None
    if value.shape != (COMMAND_SIZE,):
        raise ControllerError(f"controller {name} returned a command of shape {value.shape}, "
                              f"not ({COMMAND_SIZE},), at tau = {observation.vector[0]:.3f} s")
    if not np.isfinite(value).all():
        raise ControllerError(f"controller {name} returned a command that is not finite "
                              f"({np.array2string(value, precision=4)}) at tau = "
                              f"{observation.vector[0]:.3f} s")
    out[:] = value
