"""Task languages: Task Temporal Logic (formulas, parsing, satisfaction, progression,
decomposition) and LTL (parsed, made a minimal deterministic automaton, run as a task).

The semantics, and the decisions taken where the paper is silent, are in ``docs/logic.md``.
Everything here is pure Python over immutable, hashable values. An LTL task
(`AutomatonTask`, from ``parse_task("ltl:...")``) goes wherever a TTL formula goes:
`progress`, `decompose`, `depth`, `unsafe_symbols` and `propositions` take either. LTL with no
good prefix (``G F a``, ``F G a``) is an infinite-horizon `BuchiTask` (Spot, the ``omega``
extra). Every kind speaks the task protocol of `fdo.logic.task` (status, advance with its
accepting visits, candidates, falsifying), the one way tasks reach the rest of fdo.
"""

from types import ModuleType as _ModuleType

from fdo.logic.ltl.automaton import (
    Automaton,
    AutomatonTask,
    NotCoSafe,
    ReachAvoid,
    task_of,
    to_automaton,
)
from fdo.logic.ltl.buchi import BuchiAutomaton, BuchiTask, to_buchi
from fdo.logic.ltl.syntax import LTL, nnf, parse_ltl
from fdo.logic.ltl.tasks import (
    DEEPLTL_FLAT,
    DEEPLTL_FLAT_INFINITE,
    DEEPLTL_LETTER,
    DEEPLTL_LETTER_INFINITE,
    DEEPLTL_ZONES,
    DEEPLTL_ZONES_INFINITE,
    LTL_FAMILIES,
    TASK_SETS,
    is_ltl,
    parse_task,
    sample_ltl2action_eventually,
    sample_ltl2action_until,
)
from fdo.logic.task import (
    Candidate,
    Status,
    Task,
    accepts_lasso,
    advance,
    candidates,
    falsifying,
    is_accepted,
    is_infinite,
    is_open,
    is_rejected,
)
from fdo.logic.ttl.conjunction import Conjunction, subgoal_names, subgoal_of
from fdo.logic.ttl.decomposition import decompose, depth
from fdo.logic.ttl.formula import (
    FALSE,
    MAX_NESTING,
    TRUE,
    AnyOf,
    Choice,
    Constant,
    Formula,
    FormulaError,
    Literal,
    LiteralLike,
    Reach,
    Sequence,
    Until,
    any_of,
    choice,
    literals,
    nesting,
    propositions,
    seq,
    size,
)
from fdo.logic.ttl.ltlf import to_ltlf
from fdo.logic.ttl.parser import parse
from fdo.logic.ttl.progression import implies, progress, simplify, unsafe_symbols
from fdo.logic.ttl.sampling import (
    P_NEGATED,
    family_sampler,
    is_family,
    sample_dnf,
    sample_long_horizon,
    sample_recursive,
    sample_sequence,
)
from fdo.logic.ttl.semantics import satisfies


def clear_caches() -> None:
    """Empty the memo tables of progression and decomposition (for benchmarks and long runs)."""
    from fdo.logic.ltl import automaton, buchi
    from fdo.logic.ltl import progress as ltl_progress
    from fdo.logic.ttl import decomposition, formula, progression

    for cached in (
        progression._progress,
        progression.simplify,
        progression.implies,
        decomposition._sequences,
        decomposition._depth,
        formula._text,
        formula.propositions,
        ltl_progress._prog,
        automaton._literal_sequences,
        buchi._candidates,
    ):
        cached.cache_clear()


# everything imported above and `clear_caches`: the submodules' names are listed once, where
# they are defined
__all__ = sorted(
    name
    for name, value in dict(globals()).items()
    if not name.startswith("_") and not isinstance(value, _ModuleType)
)
