"""Generate CLI options from a config dataclass: one ``--field-name`` per field, with the field's
docstring as its ``--help`` text, so the CLI and the config never drift apart."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import re
import textwrap
import typing

import typer


def field_docs(cls) -> dict[str, str]:
    """Attribute docstrings (the string literal right after a field) of a dataclass."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    docs = {}
    for node, nxt in zip(body, body[1:]):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(nxt, ast.Expr)
            and isinstance(nxt.value, ast.Constant)
            and isinstance(nxt.value.value, str)
        ):
            docs[node.target.id] = plain(" ".join(nxt.value.value.split()))
    return docs


def plain(text: str) -> str:
    """A docstring's reStructuredText markup as a terminal shows it: ``x`` and `x` as 'x'."""
    text = re.sub(r"``([^`]+)``", r"'\1'", text)
    return re.sub(r"(?<![`\w])`([^`]+)`(?!`)", r"'\1'", text)


def _optional_number(tp):
    """``float | None`` or ``int | None``: the number type (such a field is given as a number or
    ``none``), else None."""
    args = typing.get_args(tp)
    if type(None) in args and len(args) == 2:
        inner = next(a for a in args if a is not type(None))
        return inner if inner in (int, float) else None
    return None


def _cli_type(tp):
    origin = typing.get_origin(tp)
    if origin is typing.Literal:
        return str
    if origin is tuple:
        return str  # given as "a,b"
    if _optional_number(tp):
        return str  # a number, or "none" to unset a preset's value
    return tp


def _fields(classes) -> tuple[list, dict, dict]:
    """The fields of a dataclass or of several (a config and its sections), their type hints
    and docstrings."""
    classes = classes if isinstance(classes, tuple) else (classes,)
    fields, hints, docs = [], {}, {}
    for cls in classes:
        fields += dataclasses.fields(cls)
        hints.update(typing.get_type_hints(cls))
        docs.update(field_docs(cls))
    return fields, hints, docs


def config_parameters(
    classes, skip: set[str], minimum: dict[str, int] | None = None
) -> list[inspect.Parameter]:
    """One keyword-only typer option per field of ``classes`` (a dataclass, or a tuple of
    them) not in ``skip``, default None (not given); ``minimum`` bounds some numeric fields at
    the command line (``min=``)."""
    minimum = minimum or {}
    fields, hints, docs = _fields(classes)
    params = []
    for f in fields:
        if f.name in skip:
            continue
        tp = _cli_type(hints[f.name])
        params.append(
            inspect.Parameter(
                f.name,
                inspect.Parameter.KEYWORD_ONLY,
                annotation=typing.Optional[tp],  # noqa: UP045 (tp is a runtime value)
                default=typer.Option(
                    None,
                    help=docs.get(f.name, ""),
                    rich_help_panel=_panel(f.name),
                    **({"min": minimum[f.name]} if f.name in minimum else {}),
                ),
            )
        )
    return params


def overrides(classes, values: dict) -> dict:
    """The options the user gave (not None), converted to the field types."""
    hints = _fields(classes)[1]
    out = {}
    for name, value in values.items():
        if value is None or name not in hints:
            continue
        if typing.get_origin(hints[name]) is tuple:
            value = tuple_value(value, hints[name], "--" + name.replace("_", "-") + " ")
        elif inner := _optional_number(hints[name]):
            flag = "--" + name.replace("_", "-")
            if str(value).strip().lower() == "none":
                value = None
            else:
                try:
                    value = inner(value)
                except (TypeError, ValueError):
                    raise ValueError(
                        f"{flag} {value!r}: expected {inner.__name__} or none (unset)"
                    ) from None
        out[name] = value
    return out


def tuple_value(value, tp, flag: str) -> tuple:
    """The value of a tuple field ``tp`` as given on the command line: ``64,64``, ``[64, 64]``,
    ``(64, 64)`` or a list (``--set``'s JSON); ``flag`` names it in the error ("--hidden ",
    "--set hidden=")."""
    inner = typing.get_args(tp)[0]
    if isinstance(value, (list, tuple)):
        items = list(value)
    else:
        text = str(value).strip()
        if text[:1] + text[-1:] in ("[]", "()"):
            text = text[1:-1]
        items = [v.strip() for v in text.split(",")] if text.strip() else []
    try:  # a JSON number stays itself: the config refuses 64.5 for an int, not rounds it
        return tuple(inner(v) if isinstance(v, str) else v for v in items)
    except (TypeError, ValueError):
        raise ValueError(
            f"{flag}{value!r}: expected comma-separated {inner.__name__} values, "
            f"e.g. {flag}{','.join([str(inner(1))] * 2)}"
        ) from None


def tuple_fields(classes, values: dict) -> dict:
    """``values`` with those of the tuple fields of ``classes`` read as tuples (`tuple_value`);
    other keys, known or not, are left for the config to check."""
    hints = _fields(classes)[1]
    return {
        k: tuple_value(v, hints[k], f"--set {k}=")
        if k in hints and typing.get_origin(hints[k]) is tuple
        else v
        for k, v in values.items()
    }


def comma_names(text: str | None) -> list[str] | None:
    """``"a, b,"`` -> ``["a", "b"]``; None (or nothing) -> None."""
    names = [n.strip() for n in text.split(",") if n.strip()] if text else []
    return names or None


def _panel(name: str) -> str:
    """The ``--help`` panel of a training field: shared, the grids' DQN, the PPO learner of the
    continuous worlds, or evaluation and files."""
    from fdo.agents.config import DQN_FIELDS, EVAL_FIELDS, PPO_FIELDS

    if name in DQN_FIELDS:
        return "DQN (grid worlds)"
    if name in PPO_FIELDS:
        return "PPO (continuous worlds)"
    if name in EVAL_FIELDS:
        return "Evaluation and files"
    return "Shared by every learner"
