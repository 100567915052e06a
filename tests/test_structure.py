"""The shape of the package (issue 26): imports run one way, down the stages, with no cycle and at
the top of modules (but the documented optional heavy ones); the walk, policy and MuJoCo modules
keep no tuning number outside their config sections."""

import ast
import pathlib

import driftless

ROOT = pathlib.Path(driftless.__file__).parent
# Stages, lowest first: a module may import its own stage and the ones before it.
STAGES = [
    {"errors", "schema", "sweep", "arc", "artifacts", "driftless"},
    {"model"}, {"control"}, {"gaits"}, {"stability"}, {"arcs"}, {"planning"}, {"walk"}, {"policy"},
    {"viz"}, {"experiments"}, {"cache", "config"}, {"pipeline"}, {"commands"}, {"cli"},
]
# Imports inside functions that are allowed, with why: (module, imported module).
LAZY = {
    ("driftless.cli", "driftless.commands"): "the whole library, loaded after parsing: --help stays quick",
    ("driftless.walk.spec", "driftless.walk.mujoco_walker"): "mujoco, loaded only when a MuJoCo walker is built",
    ("driftless.sweep", "distributed"): "Dask, loaded only when a sweep runs on a cluster",
    ("driftless.viz.figure", "matplotlib"): "matplotlib, loaded on the first figure: commands that draw nothing "
                                           "start about 0.7 s sooner",
}
# Module-level numbers of the walk, policy and MuJoCo modules that are not tuning: (module, name).
NOT_TUNING = {
    ("driftless.model.mjcf", "PLATE_HALF_M"): "the robot's foot, as the MJCF writes it",
    ("driftless.model.mjcf", "PLATE_THICKNESS_M"): "the robot's foot",
    ("driftless.model.mjcf", "PLATE_MASS_KG"): "the robot's foot",
    ("driftless.model.mjcf", "TORQUE_LIMIT_NM"): "the motors' range in the MJCF",
    ("driftless.model.mjcf", "FOOT_HOLD_LIMIT_NM"): "the foot motors' range in the MJCF",
    ("driftless.model.mjcf", "TIMESTEP_S"): "the MJCF's simulation step",
    ("driftless.model.mjcf", "CONTACT"): "the MJCF's contact model (docs/mujoco.md)",
    ("driftless.model.mjcf", "LEGS"): "which side each leg's hip is on",
    ("driftless.walk.mujoco_loop", "MAX_P"): "the C loop's room for path parameters (a buffer's size)",
    ("driftless.walk.mujoco_walker", "BUDGET_ALL"): "'no bound' on the C loop's steps (a sentinel)",
}


def _modules():
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT.parent).with_suffix("")
        name = ".".join(rel.parts)
        yield name.removesuffix(".__init__"), path


def _imports(name, path):
    """(imported module, line, outside every function?) of every import of a module."""
    tree = ast.parse(path.read_text())
    pkg = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    inner = {id(n) for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))
             for n in ast.walk(f)}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[:len(pkg.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
            if node.level and not node.module:  # from . import x: the module x
                targets = targets[1:]
        elif isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        else:
            continue
        for t in targets:
            yield t, node.lineno, id(node) not in inner


def _graph():
    mods = dict(_modules())
    edges = {m: set() for m in mods}
    lazy = []
    for m, path in mods.items():
        for t, line, at_top in _imports(m, path):
            if t in mods and t != m:
                edges[m].add(t)
                if not at_top:
                    lazy.append((m, t, line))
            elif not at_top and not t.startswith("driftless") and (m, t.split(".")[0]) not in LAZY:
                lazy.append((m, t.split(".")[0], line))
    return edges, lazy


def _stage(module: str) -> int:
    part = module.split(".")[1] if "." in module else module
    return next(i for i, s in enumerate(STAGES) if part in s)


def test_no_import_cycle():
    edges, _ = _graph()
    state, stack, cycles = {}, [], []

    def visit(u):
        state[u] = 1
        stack.append(u)
        for v in sorted(edges[u]):
            if state.get(v) == 1:
                cycles.append(stack[stack.index(v):] + [v])
            elif not state.get(v):
                visit(v)
        stack.pop()
        state[u] = 2
    for m in sorted(edges):
        if not state.get(m):
            visit(m)
    assert not cycles, cycles


def test_imports_run_down_the_stages():
    edges, _ = _graph()
    up = [(a, b) for a, bs in edges.items() for b in bs if _stage(b) > _stage(a)]
    assert not up, f"imports running up the stages: {up}"


def test_imports_are_at_the_top_of_modules():
    _, lazy = _graph()
    bad = sorted({(m, t, line) for m, t, line in lazy if (m, t) not in LAZY})
    assert not bad, f"imports inside functions (move them up, or document them in LAZY): {bad}"


def _numbers(node) -> bool:
    """Whether an expression is a literal number, or a tuple, list or dict built of them."""
    if isinstance(node, ast.Constant):
        return isinstance(node.value, (int, float)) and not isinstance(node.value, bool)
    if isinstance(node, ast.UnaryOp):
        return _numbers(node.operand)
    if isinstance(node, ast.BinOp):
        return _numbers(node.left) and _numbers(node.right)
    if isinstance(node, (ast.Tuple, ast.List)):
        return bool(node.elts) and any(_numbers(e) for e in node.elts)
    if isinstance(node, ast.Dict):
        return any(_numbers(v) for v in node.values)
    return False


def test_no_tuning_number_outside_its_config_section():
    """A module-level number in the walk, policy or MuJoCo modules is a setting that belongs in
    ``[execute]``, ``[supervisor]`` or ``[mujoco]`` (or is the MJCF's description of the robot)."""
    found = []
    for name, path in _modules():
        if not (name.startswith(("driftless.walk", "driftless.policy")) or "mujoco" in name or "mjcf" in name):
            continue
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, (ast.Assign, ast.AnnAssign)) and node.value is not None and _numbers(node.value):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                found += [(name, t.id) for t in targets if isinstance(t, ast.Name)]
    bad = [f for f in found if f not in NOT_TUNING]
    assert not bad, f"module-level numbers (move them to a config section): {bad}"
    assert found, "the scan found nothing at all: it is not looking where it should"


def test_the_scan_catches_a_number_and_a_lazy_import():
    """The checks above can fail: a module with a constant and an import inside a function."""
    tree = ast.parse("X = 3.5\nY = (1, 2)\nZ = 'a'\ndef f():\n    import os\n")
    assert [_numbers(n.value) for n in tree.body[:3]] == [True, True, False]
    assert [t for t, _, top in _imports("driftless.x", _fake(tree)) if not top] == ["os"]


def _fake(tree):
    class P:
        name = "x.py"

        def read_text(self):
            return ast.unparse(tree)
    return P()
