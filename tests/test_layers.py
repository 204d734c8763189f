"""The layers of docs/architecture.md: a module imports only its own layer and the ones below."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "fdo"
ORDER = ["logic", "envs", "nets", "agents", "planner", "evaluate", "viz", "cli"]
# evaluate, viz and cli sit side by side at the top; viz draws what evaluate computes
RANK = {name: i for i, name in enumerate(ORDER)} | {"viz": 5, "cli": 6}


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


@pytest.mark.parametrize("layer", ORDER)
def test_a_layer_never_imports_a_higher_one(layer):
    bad = []
    for path in sorted((ROOT / layer).rglob("*.py")):
        for name in _imports(path):
            parts = name.split(".")
            if parts[0] == "fdo" and len(parts) > 1 and parts[1] in RANK:
                if RANK[parts[1]] > RANK[layer]:
                    bad.append(f"{path.relative_to(ROOT)} imports {name}")
    assert not bad, "\n".join(bad)


def _module_imports(path: Path, modules) -> set[str]:
    """The fdo modules a module imports when it is loaded (not inside a function, not only for
    type checkers): ``from package import module`` imports the module."""
    names = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                names.add(sub if sub in modules else node.module)
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
    return {n for n in names if n in modules}


def test_no_module_imports_itself_in_a_circle():
    modules = {}
    for path in ROOT.rglob("*.py"):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    graph = {name: _module_imports(p, modules) - {name} for name, p in modules.items()}

    def circle_from(start: str) -> list[str] | None:
        path, seen = [start], set()

        def walk(node: str) -> list[str] | None:
            for nxt in sorted(graph[node]):
                if nxt == start:
                    return [*path, start]
                if nxt not in seen and not nxt.startswith(start + "."):
                    seen.add(nxt)
                    path.append(nxt)
                    found = walk(nxt)
                    if found:
                        return found
                    path.pop()
            return None

        return walk(start)

    # a package importing its own modules (its __init__) is no circle; a module importing
    # something that imports it back is
    circles = [c for c in map(circle_from, sorted(modules)) if c]
    assert not circles, "\n".join(" -> ".join(c) for c in circles)
