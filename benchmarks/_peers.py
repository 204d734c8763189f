"""The peers' published numbers (``peers.json`` beside this file), as the tables print them.

A script in this folder imports it at its top (``sys.path[0]`` is this folder when the script
runs); a test that loads such a script by its path puts this folder on ``sys.path`` first.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

FILE = Path(__file__).with_name("peers.json")


@functools.cache
def peer_cells(table: str) -> dict[str, tuple[str, ...]]:
    """Task -> one cell per peer of ``table`` ("letterworld", "pointltl2", "infinite"), in the
    table's column order, each peer's numbers written with the task's ``cell`` format (else the
    table's), e.g. ``"0.922 / 303"``."""
    tables = json.loads(FILE.read_text(encoding="utf-8"))["tables"]
    if table not in tables:
        raise ValueError(f"{FILE.name} has no table {table!r}; known: {', '.join(tables)}")
    t = tables[table]
    return {key: tuple(_cell(row, peer, t["cell"]) for peer in t["peers"]) for key, row in
            t["tasks"].items()}  # fmt: skip


def _cell(row: dict, peer: str, cell: str) -> str:
    """One peer's numbers in the cell format; a peer without them (null) is "–", and a
    number the peer could not have (the steps of a task it never solved) is "–" too."""
    values = row.get(peer)
    if values is None:
        return "–"
    fmt = row.get("cell", cell)
    parts = fmt.split(" / ")
    if len(values) < fmt.count("{"):  # e.g. success 0.000 and no steps
        return " / ".join(p.format(v) for p, v in zip(parts, values)) + " / –"
    return fmt.format(*values)
