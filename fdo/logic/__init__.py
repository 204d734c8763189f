"""Task Temporal Logic: formulas, parsing, satisfaction, progression and decomposition.

The contract is ``shared/design/semantics.md``; ``docs/logic.md`` documents the decisions taken
where it is silent. Everything here is pure Python over immutable, hashable formula values.
"""

from fdo.logic.decomposition import decompose, depth
from fdo.logic.formula import (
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
from fdo.logic.ltlf import to_ltlf
from fdo.logic.parser import parse
from fdo.logic.progression import implies, progress, simplify, unsafe_symbols
from fdo.logic.sampling import (
    P_NEGATED,
    family_sampler,
    is_family,
    sample_dnf,
    sample_long_horizon,
    sample_recursive,
    sample_sequence,
)
from fdo.logic.semantics import satisfies


def clear_caches() -> None:
    """Empty the memo tables of progression and decomposition (for benchmarks and long runs)."""
    from fdo.logic import decomposition, formula, progression

    for cached in (
        progression._progress,
        progression.simplify,
        progression.implies,
        decomposition._sequences,
        decomposition._depth,
        formula._text,
        formula.propositions,
    ):
        cached.cache_clear()


__all__ = [
    "FALSE",
    "MAX_NESTING",
    "P_NEGATED",
    "TRUE",
    "AnyOf",
    "Choice",
    "Constant",
    "Formula",
    "FormulaError",
    "Literal",
    "LiteralLike",
    "Reach",
    "Sequence",
    "Until",
    "any_of",
    "choice",
    "clear_caches",
    "decompose",
    "depth",
    "family_sampler",
    "implies",
    "is_family",
    "literals",
    "nesting",
    "parse",
    "progress",
    "propositions",
    "sample_dnf",
    "sample_long_horizon",
    "sample_recursive",
    "sample_sequence",
    "satisfies",
    "seq",
    "simplify",
    "size",
    "to_ltlf",
    "unsafe_symbols",
]
