"""The ``shipland`` command: its parser, built from the sub-commands of this package, and the
handling of errors.

Bad input ends with one line on stderr naming the field and what is allowed, exit status 2, no
traceback; so do a folder that cannot be written, a file-system error and a run too large for the
machine. Anything else is an internal fault: one line, exit status 1, and the traceback in
``shipland-error.log`` of the output folder (``--debug`` prints it instead). A simulation that
diverges or loses the target is an outcome, not an error: its files are written and its status
printed.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path

from shipland.cli.common import (
    _SUBCOMMANDS,
    EXIT_BAD_INPUT,
    EXIT_INTERNAL,
    error_line,
)

ERROR_LOG_NAME = "shipland-error.log"


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``shipland: error: ...``, exit status 2
    (argparse prints the usage first; ``--help`` still shows it)."""

    def error(self, message: str):
        command = self.prog.removeprefix("shipland").strip()
        where = f"{command}: " if command else ""
        print(f"shipland: error: {where}{message} (see '{self.prog} --help')", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


#: The modules of this package that register sub-commands, in the order of ``--help``.
COMMAND_MODULES = ("run", "predict", "sea", "rao", "campaign", "envelope", "report", "render",
                   "blocks")


def _load_commands() -> None:
    """Import every sub-command module: each registers itself with ``subcommand``."""
    import importlib

    for module in COMMAND_MODULES:
        importlib.import_module(f"shipland.cli.{module}")


def build_parser() -> argparse.ArgumentParser:
    from shipland.metadata import __version__

    parser = OneLineParser(
        prog="shipland",
        description="Vision-based helicopter landing on a moving ship: constrained IBVS "
                    "(Huang, Zhu, Zheng, Low).",
    )
    parser.add_argument("--version", action="version", version=f"shipland {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="on an internal fault, print the traceback instead of writing it "
                             "to a log file")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _load_commands()
    for register in _SUBCOMMANDS:
        register(sub)
    for command in sub.choices.values():  # also after the command: shipland run A --debug
        command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                             help="on an internal fault, print the traceback")
    return parser


def _write_error_log(args: argparse.Namespace, exc: BaseException) -> Path | None:
    """Write the traceback of an internal fault into the output folder (or the temporary
    folder when there is none yet); returns the log's path, or None if it could not be written."""
    import tempfile
    import traceback

    text = "".join(traceback.format_exception(exc))
    folders = [getattr(args, "error_log_dir", None), Path(tempfile.gettempdir())]
    for folder in folders:
        if folder is None:
            continue
        path = Path(folder) / ERROR_LOG_NAME
        try:
            path.write_text(f"shipland {' '.join(sys.argv[1:])}\n{text}")
        except OSError:
            continue
        return path
    return None


def _os_error_text(exc: OSError) -> str:
    where = f"{exc.filename}: " if exc.filename else ""
    return f"{where}{exc.strerror or exc}"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``shipland`` command.

    Exit status: 0 done (a run that diverged, lost the target or found no window included),
    2 bad input or a file-system or memory problem, 1 an internal fault, 130 interrupted,
    143 terminated (SIGTERM: a campaign stops its workers and keeps its rows, as on Ctrl-C).
    """
    import matplotlib

    matplotlib.use("Agg")
    from shipland.config import ConfigError
    from shipland.prediction.ar import PredictionError
    from shipland.ship.recorded import RecordError

    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    args.argv = argv  # the command line, for the provenance of what it writes
    previous_handler = _stop_on_sigterm()
    try:
        return int(args.func(args) or 0)
    except ConfigError as exc:
        error_line(exc)
    except PredictionError as exc:
        error_line(f"prediction: {exc}")
    except RecordError as exc:
        error_line(exc)
    except MemoryError as exc:
        error_line(f"out of memory ({exc or 'an array did not fit'}); shorten the run, raise "
               "simulation.dt_s or simulation.log_period_s, or run fewer workers")
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as exc:
        error_line(_os_error_text(exc))
    except KeyboardInterrupt:
        print("shipland: interrupted", file=sys.stderr)
        return 130
    except _Terminated:
        print("shipland: terminated", file=sys.stderr)
        return 128 + signal.SIGTERM
    except Exception as exc:  # noqa: BLE001 - an internal fault: one line, the log for the rest
        if args.debug:
            raise
        log = _write_error_log(args, exc)
        where = f"; the traceback is in {log}" if log else ""
        error_line(f"internal error: {type(exc).__name__}: {exc}{where} (--debug prints it)")
        return EXIT_INTERNAL
    finally:
        if previous_handler is not None:
            signal.signal(signal.SIGTERM, previous_handler)
    return EXIT_BAD_INPUT


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that a command stops as on Ctrl-C: a campaign
    stops its worker processes and keeps the rows written so far."""


def _raise_terminated(signum, frame) -> None:
    raise _Terminated


def _stop_on_sigterm():
    """Turn SIGTERM into :class:`_Terminated` for the command's duration (in the main thread
    only); the handler it replaced, to restore, or None where none was set."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _raise_terminated)


if __name__ == "__main__":
    sys.exit(main())
