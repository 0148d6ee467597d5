"""The ``shipland`` command line: every sub-command, one module each.

==================  ===================================================
module              sub-commands
==================  ===================================================
``run``             ``run``, ``compare``, ``validate``, ``schema``
``predict``         ``predict`` (the ship-motion predictor alone)
``sea``             ``sea`` (a sea state's spectra and deck motion)
``campaign``        ``campaign``, ``replay``
``report``          ``report``
``render``          ``render`` (the rendered camera's frames)
``blocks``          ``blocks`` (the blocks of a scenario's closed loop)
==================  ===================================================

:mod:`shipland.cli.common` holds what they share; :mod:`shipland.cli.main` builds the parser and
turns errors into one line and an exit status.
"""

from shipland.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_INTERNAL,
    add_format_option,
    add_run_options,
    output_dir,
    overrides_from_args,
    prepare_output_dir,
    subcommand,
)
from shipland.cli.main import ERROR_LOG_NAME, build_parser, main
from shipland.cli.run import print_metrics_summary, save_run_figures, scenario_json_schema

__all__ = [
    "ERROR_LOG_NAME",
    "EXIT_BAD_INPUT",
    "EXIT_INTERNAL",
    "add_format_option",
    "add_run_options",
    "build_parser",
    "main",
    "output_dir",
    "overrides_from_args",
    "prepare_output_dir",
    "print_metrics_summary",
    "save_run_figures",
    "scenario_json_schema",
    "subcommand",
]
