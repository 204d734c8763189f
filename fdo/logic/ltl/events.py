"""The alphabet an LTL task's automaton reads, shared by the co-safe automaton
(`fdo.logic.ltl.automaton`) and the infinite-horizon one (`fdo.logic.ltl.buchi`).

An event is the set of mentioned propositions true at a step. Worlds whose steps hold at most one
proposition (the grid and zone worlds) use ``single_event=True``: "no proposition" plus one event
per mentioned proposition. With ``single_event=False`` every subset is an event (FlatWorld's
overlapping circles). A proposition the formula does not mention acts as the empty event.
"""

from __future__ import annotations

from itertools import product

from fdo.logic.ltl.syntax import atoms
from fdo.logic.ttl.formula import FormulaError

MAX_SINGLE_EVENT_PROPS = 64
MAX_SUBSET_PROPS = 10
"""``single_event=False`` has ``2^n`` events: at most this many mentioned propositions."""


def alphabet(mentioned, single_event: bool) -> tuple[frozenset[str], ...]:
    """The events over the sorted ``mentioned`` propositions (module docstring)."""
    mentioned = sorted(mentioned)
    if single_event:
        if len(mentioned) > MAX_SINGLE_EVENT_PROPS:
            raise FormulaError(f"the task mentions more than {MAX_SINGLE_EVENT_PROPS} propositions")
        return (frozenset(),) + tuple(frozenset((p,)) for p in mentioned)
    if len(mentioned) > MAX_SUBSET_PROPS:
        raise FormulaError(
            f"single_event=False has 2^n events: at most MAX_SUBSET_PROPS = "
            f"{MAX_SUBSET_PROPS} propositions, the task mentions {len(mentioned)}"
        )
    return tuple(
        frozenset(p for p, bit in zip(mentioned, bits) if bit)
        for bits in product((0, 1), repeat=len(mentioned))
    )


def vocabulary_of(mentioned, propositions) -> tuple[str, ...]:
    """The vocabulary of a task that mentions ``mentioned``, in a world with ``propositions``
    (None: the mentioned ones, sorted); ValueError naming what the world lacks."""
    vocabulary = tuple(sorted(mentioned)) if propositions is None else tuple(propositions)
    unknown = sorted(set(mentioned) - set(vocabulary))
    if unknown:
        raise ValueError(
            f"the task names {', '.join(map(repr, unknown))}, not among the propositions "
            f"{', '.join(vocabulary)}"
        )
    return vocabulary


class EventIndex:
    """``event(true_props)``: the index of a step's event, for an automaton with ``formula``,
    ``vocabulary``, ``events`` and ``single_event``; `index_events` (from its
    ``__post_init__``) sets ``mentioned`` and the lookup. Two automata of one kind are equal
    when they are of the same formula over the same events."""

    def index_events(self) -> None:
        self.mentioned = tuple(sorted(atoms(self.formula)))
        self._index = {e: i for i, e in enumerate(self.events)}
        self._key = (str(self.formula), self.vocabulary, self.single_event)

    def __eq__(self, other) -> bool:
        return type(other) is type(self) and self._key == other._key

    def __hash__(self) -> int:
        return hash(self._key)

    def event(self, true_props) -> int:
        """The event index of a step whose true propositions are ``true_props``."""
        mine = frozenset(true_props) & frozenset(self.mentioned)
        if self.single_event and len(mine) > 1:
            raise ValueError(
                f"a step holds {', '.join(sorted(mine))} at once, but this automaton was built "
                "for worlds where at most one proposition holds (single_event=True)"
            )
        return self._index[mine]


__all__ = [
    "MAX_SINGLE_EVENT_PROPS",
    "MAX_SUBSET_PROPS",
    "EventIndex",
    "alphabet",
    "vocabulary_of",
]
