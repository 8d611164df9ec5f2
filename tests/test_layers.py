"""The package's layers only look down: params → measure → models → control → sim → ocp → identify →
robustness → uncertainty → sweeps → reports → cli. Every import of a wheeliekit module, at the top of a file or inside a function, is
read from the source with ast; an import of a higher layer, or a cycle between modules, fails."""

import ast
from pathlib import Path

import wheeliekit

LAYERS = ("params", "measure", "models", "control", "sim", "ocp", "identify", "robustness", "uncertainty", "sweeps",
          "reports", "cli")
PACKAGE = Path(wheeliekit.__file__).parent


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports() -> dict[str, set[str]]:
    graph = {}
    for path in PACKAGE.rglob("*.py"):
        name, found = _module_name(path), set()
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                found |= {a.name for a in node.names if a.name.startswith("wheeliekit")}
            elif isinstance(node, ast.ImportFrom):
                if node.level:  # relative: resolve against the importing package
                    base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                    target = f"{base}.{node.module}" if node.module else base
                else:
                    target = node.module or ""
                if target.startswith("wheeliekit"):
                    found.add(target)
        graph[name] = found
    return graph


def _layer(module: str) -> int | None:
    parts = module.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else None


def test_no_module_imports_a_layer_above_it():
    upward = [(a, b) for a, targets in _imports().items() for b in targets
              if _layer(a) is not None and _layer(b) is not None and _layer(b) > _layer(a)]
    assert upward == [], f"upward imports: {upward}"


def test_no_import_cycle():
    graph = _imports()
    modules = {m: {t for t in targets if t in graph and t != m} for m, targets in graph.items()}
    state, cycles = {}, []

    def visit(m, stack):
        state[m] = "open"
        for t in sorted(modules[m]):
            if state.get(t) == "open":
                cycles.append(stack[stack.index(t):] + [t])
            elif t not in state:
                visit(t, stack + [t])
        state[m] = "done"

    for m in sorted(modules):
        if m not in state:
            visit(m, [m])
    assert cycles == [], f"import cycles: {cycles}"
