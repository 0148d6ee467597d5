"""How the hot path is compiled.

``kernel`` compiles a function of the closed loop that never allocates: it only reads and writes
arrays it is given. Such functions are compiled without numba's reference counting (NRT), whose
atomic increments on every array passed, sliced or taken from a tuple cost about two thirds of a
closed-loop step otherwise (``benchmarks/bench_closed_loop.py``). A kernel that tried to allocate
would fail to compile, so the rule is enforced, not hoped for. Functions that allocate use
``compiled``. Both are cached on disk and both run uncompiled under
``NUMBA_DISABLE_JIT=1``.

The disk cache is keyed by the sources: numba checks only the file that defines a function, so
a change to a kernel it calls from another file, or to a constant it reads, would load stale
machine code. :func:`configure_cache` (run when ``shipland`` is imported, before any function is
compiled) puts the cache in a folder named after a SHA-256 of the package's source files (all but
the Python-only command line, configuration, campaigns and analysis), so any change to them
starts a fresh cache; a few older folders are kept for switching back.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TextIO

import numba
from numba import njit
from numba.core import errors, types
from numba.core.registry import CPUDispatcher

PACKAGE_DIR = Path(__file__).resolve().parent
#: Cache folders of other source digests kept beside the current one.
KEEP_OLD_CACHES = 3
#: Parts of the package that run in Python only: no compiled function and no constant that one
#: reads lives there (a test checks it), so editing them keeps the cache.
#: Entries are top-level parts of the package or paths inside it.
PYTHON_ONLY = ("analysis", "campaign", "config", "report", "cli", "perception", "__main__.py",
               "metadata.py", "jsonio.py", "sim/simulate.py", "sim/result.py", "sim/metrics.py",
               "sim/timeseries.py", "streams.py", "ship/bem.py", "ship/hull.py",
               "prediction/forecaster.py", "prediction/model.py", "control/interface.py",
               "sim/world.py", "envs", "numerics/threads.py")


def compiled_sources(package_dir: Path = PACKAGE_DIR) -> list[Path]:
    """The source files whose change can change compiled code: all but :data:`PYTHON_ONLY`."""
    def python_only(path: Path) -> bool:
        relative = path.relative_to(package_dir)
        return relative.parts[0] in PYTHON_ONLY or relative.as_posix() in PYTHON_ONLY

    return sorted(path for path in package_dir.rglob("*.py") if not python_only(path))


def source_digest(package_dir: Path = PACKAGE_DIR) -> str:
    """SHA-256 (hex) of numba's version and the relative path and bytes of every file of
    :func:`compiled_sources`."""
    digest = hashlib.sha256(numba.__version__.encode())
    for path in compiled_sources(package_dir):
        digest.update(path.relative_to(package_dir).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def _writable_dir(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError:
        return False
    return True


def configure_cache(base: Path | None = None) -> Path:
    """Point numba's disk cache at ``BASE/src-<digest>`` and return that folder.

    ``BASE`` is ``$NUMBA_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/shipland/numba`` (or
    ``~/.cache/shipland/numba``), else a folder in the temporary directory when that is not
    writable. Folders of other digests beyond the newest :data:`KEEP_OLD_CACHES` are removed.
    """
    if base is None:
        env = os.environ.get("NUMBA_CACHE_DIR")
        xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        base = Path(env) if env else Path(xdg) / "shipland" / "numba"
    folder = base / f"src-{source_digest()[:16]}"
    if not _writable_dir(folder):
        base = Path(tempfile.gettempdir()) / f"shipland-numba-{os.getuid()}"
        folder = base / folder.name
        _writable_dir(folder)
    numba.config.CACHE_DIR = str(folder)
    try:
        os.utime(folder)  # the folder in use is the newest
        old = sorted((p for p in base.iterdir() if p.is_dir() and p.name.startswith("src-")
                      and p != folder), key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        old = []
    for stale in old[KEEP_OLD_CACHES:]:
        shutil.rmtree(stale, ignore_errors=True)
    return folder


CACHE_FOLDER = configure_cache()

#: A division by zero, the square root of a negative number and the like give inf or nan, as in
#: numpy, instead of raising: the closed loop's outcome checks then end such a run as
#: ``diverged`` or ``target_lost`` with what was logged up to then, where numba's default
#: (Python's rules) would raise ZeroDivisionError out of the loop and lose the run.
ERROR_MODEL = "numpy"

#: Options of every compiled function. No C-callable wrapper (``no_cfunc_wrapper``): it serves
#: only functions passed around as first-class function objects, which shipland never does, and
#: for a function that takes the loop's parameters or work arrays (tuples of dozens of arrays) it
#: costs about as much compile time as the function itself (``benchmarks/bench_compile.py``).
COMMON_OPTIONS = {"cache": True, "error_model": ERROR_MODEL, "no_cfunc_wrapper": True}



class Dispatcher(CPUDispatcher):
    """numba's dispatcher, except that a compiled caller's constant arguments do not make a
    specialization of their own: typed from compiled code, numba compiles a function anew for
    every literal value (``put(out, 3, v)``, ``put(out, 7, v)``, ...), each a full compile of
    the function and of what it calls, where the machine code after LLVM's inlining is the same.
    A function that needs the literal to be typed (none does today) still gets it."""

    def get_call_template(self, args: Any, kws: Any) -> Any:
        plain = tuple(types.unliteral(a) for a in args)
        plain_kws = {k: types.unliteral(v) for k, v in kws.items()}
        if plain == tuple(args) and plain_kws == kws:
            return super().get_call_template(args, kws)
        try:
            return super().get_call_template(plain, plain_kws)
        except errors.TypingError:
            return super().get_call_template(args, kws)


def _jit(cls: type, **options: Any) -> Callable[[Callable[..., Any]], Any]:
    """``njit(**options)`` whose dispatchers are of class ``cls`` (uncompiled under
    ``NUMBA_DISABLE_JIT=1``: the plain function)."""
    def decorate(func: Callable[..., Any]) -> Any:
        dispatcher = njit(**options)(func)
        if isinstance(dispatcher, CPUDispatcher):
            dispatcher.__class__ = cls
        return dispatcher
    return decorate


kernel = _jit(Dispatcher, _nrt=False, **COMMON_OPTIONS)
#: For compiled functions that allocate (work arrays, the integrator).
compiled = _jit(Dispatcher, **COMMON_OPTIONS)
#: A kernel that numba inlines into its compiled callers (in its IR): for the blocks of the closed
#: loop and other thin steps that take the whole parameters and work arrays, which a call would
#: otherwise pass field by field, every array as several words, on every evaluation.
inline_kernel = njit(_nrt=False, inline="always", **COMMON_OPTIONS)


class InnerDispatcher(Dispatcher):
    """The dispatcher of an :func:`inner_kernel`: compiled callers call it as any kernel; a call
    from Python, which would jump to a Python entry point that was never made, raises instead.
    """

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        raise TypeError(f"{self.py_func.__qualname__} is compiled without a Python entry point "
                        "(shipland.jit.inner_kernel): call it from compiled code")


def inner_kernel(func: Callable[..., Any]) -> Any:
    """A :data:`kernel` without a Python entry point (``no_cpython_wrapper``), for a function that
    only compiled code calls. numba otherwise makes, for every compiled function, a wrapper that
    unboxes each argument from Python objects; for one that takes the loop's parameters or work
    arrays (tuples of dozens of arrays) that wrapper costs more compile time than the function
    (about 2 s each on an empty cache, ``benchmarks/bench_compile.py``). Uncompiled
    (``NUMBA_DISABLE_JIT=1``) it is the plain Python function."""
    return _jit(InnerDispatcher, _nrt=False, no_cpython_wrapper=True, **COMMON_OPTIONS)(func)


@contextmanager
def compile_notice(dispatchers: Sequence[Any], delay_s: float = 3.0,
                   stream: TextIO | None = None) -> Iterator[None]:
    """Say on ``stream`` (default stderr) that the hot path is being compiled, if the block
    takes longer than ``delay_s`` while none of ``dispatchers`` has been compiled or loaded in
    this process yet. On a fresh machine that is about a minute, once: numba's on-disk cache
    makes later runs load it in about a second, and say nothing."""
    # the number of overloads: numba's ``signatures`` list costs about 0.2 ms per call here
    if any(len(getattr(d, "overloads", ())) for d in dispatchers):
        yield
        return
    out = stream if stream is not None else sys.stderr

    def _say() -> None:
        print("shipland: compiling the closed loop for this machine (once; it is cached "
              "for later runs) ...", file=out, flush=True)

    timer = threading.Timer(delay_s, _say)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
