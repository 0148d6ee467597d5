"""The package's structure: its packages stand on floors, each importing only from its own floor
or the floors below (imports inside functions and under ``TYPE_CHECKING`` count too); no import
circles among its modules; the loop module is wiring only."""

from __future__ import annotations

import ast
from pathlib import Path

import shipland

PACKAGE = Path(shipland.__file__).parent

#: The floors of the package, from the bottom: a package imports only from its own floor and
#: those below. The top-level modules (``shipland/__init__.py``, ``__main__.py``) are the roof.
FLOORS: tuple[tuple[str, ...], ...] = (
    ("jit", "numerics", "frames", "framework", "jsonio", "streams"),  # foundations
    ("config", "metadata"),  # the scenario schema, the package's own facts
    ("ship", "wind", "dynamics", "vision"),  # the world: sea, air, airframe, camera geometry
    ("control", "prediction", "perception", "analysis"),  # what flies and sees; figures of data
    ("sim",),  # the closed loop, a run and its metrics
    ("campaign", "report", "envs"),  # many runs, their tables and pages; Gymnasium
    ("cli",),  # every command
)
ROOF = ("shipland", "shipland.__main__")


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """Module -> the package's modules it imports anywhere in its source."""
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            graph[name].update(t for t in targets if t in modules and t != name)
    return graph


def floor_of(module: str) -> int:
    """The floor of a module of the package (``len(FLOORS)`` for the roof)."""
    if module in ROOF:
        return len(FLOORS)
    top = module.split(".")[1]
    for level, packages in enumerate(FLOORS):
        if top in packages:
            return level
    raise AssertionError(f"{module}: its package {top!r} is on no floor of FLOORS")


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """Every import of a module from a higher floor, as ``a -> b``."""
    return sorted(f"{a} -> {b}" for a, targets in graph.items() for b in targets
                  if floor_of(b) > floor_of(a))


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    cycles, done, path = [], set(), []

    def visit(node: str) -> None:
        if node in path:
            cycles.append(path[path.index(node):] + [node])
            return
        if node in done:
            return
        path.append(node)
        for target in sorted(graph[node]):
            visit(target)
        path.pop()
        done.add(node)

    for node in sorted(graph):
        visit(node)
    return cycles


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c", "a"]]
    assert find_cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_circles():
    assert find_cycles(import_graph()) == []


def test_the_floor_check_finds_an_upward_import():
    graph = {"shipland.control.x": {"shipland.sim.y"}, "shipland.sim.y": {"shipland.jit"},
             "shipland.jit": set()}
    assert upward_imports(graph) == ["shipland.control.x -> shipland.sim.y"]


def test_every_package_is_on_a_floor_and_no_import_points_upward():
    graph = import_graph()
    for module in graph:
        floor_of(module)
    assert upward_imports(graph) == []


def test_every_command_lives_in_the_cli_package():
    """No sub-package but ``cli`` registers a sub-command or builds an argument parser."""
    for path in PACKAGE.rglob("*.py"):
        relative = path.relative_to(PACKAGE)
        if relative.parts[0] == "cli":
            continue
        text = path.read_text()
        assert "@subcommand" not in text and "add_parser(" not in text, relative
    assert not [p for p in PACKAGE.rglob("cli.py")]


def test_no_block_reads_another_blocks_state_or_work():
    """Blocks talk through their ports: no module of a block (``*_block.py``) imports another
    block's module, and none reads the state or the work of another block by offset (the loop's
    layout is the diagram's, the generated module's own)."""
    blocks = {p.relative_to(PACKAGE).with_suffix("").as_posix().replace("/", "."): p
              for p in PACKAGE.rglob("*_block.py")}
    assert len(blocks) >= 12
    graph = import_graph()
    for name in blocks:
        module = f"shipland.{name}"
        others = {m for m in graph[module] if m.endswith("_block") and m != module}
        # a block may use another block's pure parameter helpers only through a function
        # named in ALLOWED (a predicate on the scenario, no state or work)
        assert others <= ALLOWED_BLOCK_IMPORTS.get(module, set()), (module, others)
        text = blocks[name].read_text()
        assert "sim.layout" not in text and "STATE_SLICES" not in text, module


#: Imports between block modules, each of a predicate on the scenario or a parameter builder.
ALLOWED_BLOCK_IMPORTS = {
    "shipland.control.visibility_block": {"shipland.control.attitude_block",
                                          "shipland.vision.camera_block"},
}


def test_the_generated_loop_is_wiring_only():
    """The loop generated from a diagram calls the blocks and holds no arithmetic of the
    method: a block's call passes signals, state slices and records, nothing computed; and
    the statements that compute (RK4, the schedule, the log's offsets) are the integrator's
    own, the same for two diagrams of different blocks."""
    from shipland.config import load_scenario
    from shipland.sim.wiring import loop_diagram

    computing = []
    for over in ({}, {"simulation.profile": "improved", "camera.model": "strapdown",
                      "camera.frame_rate_hz": 30.0, "camera.latency_s": 0.05}):
        diagram = loop_diagram(load_scenario("A", over))
        aliases = {b.name for b in diagram.blocks}
        tree = ast.parse(diagram.source())
        loop = next(n for n in tree.body if isinstance(n, ast.FunctionDef)
                    and n.name == "integrate_from")
        calls = [n for n in ast.walk(loop) if isinstance(n, ast.Call)
                 and isinstance(n.func, ast.Name)
                 and any(n.func.id.startswith(f"{name}_") for name in aliases)]
        assert len(calls) >= len(diagram.blocks)
        for call in calls:
            assert not [n for a in call.args for n in ast.walk(a) if isinstance(n, ast.BinOp)]
        computing.append({ast.unparse(n) for n in ast.walk(loop)
                          if isinstance(n, ast.Assign | ast.AugAssign)
                          and any(isinstance(m, ast.BinOp) for m in ast.walk(n))})
    assert len(computing[0]) >= 5  # the RK4 stages, the step, the schedule's tolerance
    assert computing[0] == computing[1]
