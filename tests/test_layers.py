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
