"""The peers' published numbers (``peers.json`` beside this file: DeepLTL, GCRL-LTL and
LTL2Action on DeepLTL's task sets, with their sources), as the tables print them beside ours.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

FILE = Path(__file__).with_name("peers.json")


@functools.cache
def _tables() -> dict:
    return json.loads(FILE.read_text(encoding="utf-8"))["tables"]


def peer_names(table: str) -> tuple[str, ...]:
    """The peers of ``table`` in column order."""
    return tuple(_table(table)["peers"])


def peer_cells(table: str) -> dict[str, tuple[str, ...]]:
    """Task -> one cell per peer of ``table`` ("letterworld", "pointltl2", "flatworld",
    "infinite"), in the table's column order, each peer's numbers written with the task's
    ``cell`` format (else the table's), e.g. ``"0.922 / 303"``."""
    t = _table(table)
    return {key: tuple(_cell(row, peer, t["cell"]) for peer in t["peers"]) for key, row in
            t["tasks"].items()}  # fmt: skip


def peers_of_task(text: str) -> tuple[tuple[str, ...], tuple[str, ...]] | None:
    """``(peer names, cells)`` of the task ``text`` (with or without ``ltl:``) in whichever
    table lists it; None if no peer published a number for it."""
    bare = _canonical(text.removeprefix("ltl:"))
    for name, t in _tables().items():
        for key, row in t["tasks"].items():
            if bare in (key, _canonical(row.get("task") or key)):
                return tuple(t["peers"]), peer_cells(name)[key]
    return None


@functools.cache
def _canonical(text: str) -> str:
    """LTL text as fdo prints it (so that ``(a U b)`` and ``a U b`` are one task)."""
    from fdo.logic import FormulaError, parse_ltl

    try:
        return str(parse_ltl(text))
    except (FormulaError, ValueError):
        return text.strip()


def _table(table: str) -> dict:
    tables = _tables()
    if table not in tables:
        raise ValueError(f"{FILE.name} has no table {table!r}; known: {', '.join(tables)}")
    return tables[table]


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


__all__ = ["FILE", "peer_cells", "peer_names", "peers_of_task"]
