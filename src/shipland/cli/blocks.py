"""``shipland blocks SCENARIO``: the blocks of a scenario's closed loop, what each reads, writes
and keeps, and at which rate; or the diagram as Mermaid text, or the source of the loop that is
compiled for it."""

from __future__ import annotations

import argparse

from shipland.cli.common import subcommand


@subcommand
def _register_blocks(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("blocks", help="the blocks of a scenario's closed loop: what each reads, "
                                      "writes and keeps, and at which rate")
    p.add_argument("scenario", help="A, B, SS3-SS6 (sea states) or a scenario TOML file")
    p.add_argument("--profile", choices=["paper", "improved"], default=None,
                   help="controller profile (default: the scenario's, paper)")
    p.add_argument("--camera", choices=["gimbal", "strapdown"], default=None,
                   help="gimbal or body-fixed camera (default: the scenario's)")
    from shipland.cli.common import add_controller_option

    add_controller_option(p)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any config field by dotted name (repeatable)")
    p.add_argument("--format", choices=["table", "mermaid", "source"], default="table",
                   help="table (default): a block per row; mermaid: the diagram as Mermaid "
                        "text; source: the Python source of the compiled loop")
    p.set_defaults(func=_cmd_blocks)


def _cmd_blocks(args: argparse.Namespace) -> int:
    from shipland.cli.common import controller_spec
    from shipland.config import load_scenario, parse_override
    from shipland.sim.wiring import loop_diagram

    overrides = dict(parse_override(text) for text in args.overrides)
    if args.profile:
        overrides["simulation.profile"] = args.profile
    if args.camera:
        overrides["camera.model"] = args.camera
    if args.controller:
        overrides["simulation.controller"] = controller_spec(args.controller)
    cfg = load_scenario(args.scenario, overrides)
    plan = None
    if cfg.simulation.controller:
        from shipland.control.interface import load_controller, plan_of

        plan = plan_of(load_controller(cfg.simulation.controller), cfg)
    diagram = loop_diagram(cfg, plan)
    if args.format == "mermaid":
        print(diagram.mermaid(), end="")
    elif args.format == "source":
        print(diagram.source(), end="")
    else:
        for row in diagram.describe():
            print(f"{row['block']} ({row['variant']})")
            for key in ("reads", "writes", "keeps", "updates"):
                print(f"  {key:<8} {row[key]}")
    return 0
