"""What the installed distribution says about itself: its version, where it came from, and
its optional extras.

The version is written once, in ``pyproject.toml``; :data:`__version__` reads it from the
installed distribution's metadata (:func:`importlib.metadata.version`), and ``metrics.json``,
the campaign manifest and the Parquet metadata take it from here. It is a release number of
``CHANGELOG.md``. :func:`git_state` says which commit of a git checkout the running code is
(and whether that checkout has changes not committed); :func:`provenance` is the record every
output folder carries: version, commit, seed, the command and the resolved configuration.

Parts of shipland need packages that a plain install leaves out (``pip install
"shipland[EXTRA]"``): :func:`require` imports one of them or stops with
:class:`MissingExtraError`, one line that names the extra to install.
"""

from __future__ import annotations

import functools
import importlib
import os
import shlex
import subprocess
import sys
from collections.abc import Sequence
from datetime import UTC, datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from types import ModuleType
from typing import Any

from shipland.config.loader import ConfigError

DISTRIBUTION = "shipland"

try:
    __version__: str = version(DISTRIBUTION)
except PackageNotFoundError:  # a source tree on sys.path that was never installed
    __version__ = "0+unknown"

#: The optional extras and what needs them (``pyproject.toml`` lists their packages).
EXTRAS = {
    "analysis": "xarray and pandas: SimResult.to_xarray, --format netcdf, to_pandas",
    "dask": "dask.distributed: campaign --scheduler",
    "docs": "mkdocs and its material theme: the documentation site",
    "vision": "OpenCV: camera.perception = \"rendered\" and shipland render",
    "hydro": "Capytaine and meshio: shipland rao (the shipped RAO tables need neither)",
    "gym": "Gymnasium: the environment shipland/ShipLanding-v0 (shipland.envs)",
    "rl": "stable-baselines3 (and torch): examples/train_ppo.py",
    "test": "pytest and the reference solvers of the test suite",
    "dev": "all of the above",
}


class MissingExtraError(ConfigError, ImportError):
    """An optional package is not installed; the message names the extra that brings it.

    A :class:`~shipland.config.ConfigError` (so the command line ends with one line and exit
    status 2) and an :class:`ImportError` (what Python code expects of a missing package).
    """


def require(module: str, extra: str, purpose: str) -> ModuleType:
    """Import ``module``, or say which extra to install.

    Parameters
    ----------
    module : str
        The module to import, e.g. ``"xarray"``.
    extra : str
        The extra of :data:`EXTRAS` that installs it.
    purpose : str
        What needs it, as the user asked for it (``"--format netcdf"``).

    Returns
    -------
    module

    Raises
    ------
    MissingExtraError
        ``module`` (or a package it needs) cannot be imported.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        missing = getattr(exc, "name", None) or module
        error = MissingExtraError(
            f"{purpose} needs the Python package {missing!r}, which is not installed; "
            f"install it with: pip install \"shipland[{extra}]\"")
        error.name = missing
        raise error from None


def _git(folder: Path, *args: str) -> str | None:
    """The output of ``git -C folder ARGS``, stripped; None if git fails or is missing."""
    try:
        done = subprocess.run(["git", "-C", str(folder), *args], capture_output=True, text=True,
                              timeout=10, env={**os.environ, "GIT_OPTIONAL_LOCKS": "0"})
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


@functools.cache
def git_state() -> tuple[str | None, bool | None]:
    """The commit of the git checkout this package's code runs from, and whether that checkout
    has changes to tracked files that are not committed.

    Returns
    -------
    (str or None, bool or None)
        The full commit hash and the modified flag; ``(None, None)`` where the code is not a
        tracked file of a git checkout (an installed wheel, a source archive) or git is not
        installed. Computed once per process.
    """
    here = Path(__file__).resolve().parent
    if _git(here, "ls-files", "--error-unmatch", Path(__file__).name) is None:
        return None, None
    commit = _git(here, "rev-parse", "HEAD")
    status = _git(here, "status", "--porcelain", "--untracked-files=no")
    if commit is None or status is None:
        return None, None
    return commit, bool(status)


def provenance(*, seed: Any = None, config: Any = None, command: Sequence[str] | None = None,
               **extra: Any) -> dict[str, Any]:
    """Where an output came from: the record a folder's JSON carries as ``provenance``.

    Parameters
    ----------
    seed : int, optional
        The seed of the output (a run's noise seed, a campaign's master seed).
    config : dict, optional
        The resolved configuration (``ScenarioConfig.model_dump(mode="json")``), or one per
        name (a comparison's profiles).
    command : sequence of str, optional
        The command's arguments after ``shipland``; None (a call from Python) records none.
    extra
        More fields, added after these.

    Returns
    -------
    dict
        ``shipland_version``, ``git_commit``, ``git_tree_modified`` (:func:`git_state`),
        ``created`` (UTC, ISO 8601), ``command`` (null from Python), ``python``, ``seed``,
        ``config``, then ``extra``.
    """
    commit, modified = git_state()
    return {
        "shipland_version": __version__,
        "git_commit": commit,
        "git_tree_modified": modified,
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "command": None if command is None else shlex.join(["shipland", *command]),
        "python": sys.version.split()[0],
        "seed": seed,
        "config": config,
        **extra,
    }
