"""The formula encoders of GCN-LTL and GRU-LTL: syntax-tree graphs, embeddings, tokens."""

import pytest
import torch
from hypothesis import given, settings
from logic.strategies import ALPHABET, formulas_and_constants

from fdo.logic import FALSE, TRUE, parse, progress
from fdo.nets.formula import (
    OPERATORS,
    RELATIONS,
    GRUFormulaEncoder,
    RGCNFormulaEncoder,
    detokenize,
    formula_graph,
    token_ids,
    tokenize,
)

PROPS = ("a", "b", "c", "d", "e")


def edges(graph) -> set[tuple[str, str, str]]:
    """(operand type, role, operator type) of every edge."""
    name = list(OPERATORS) + list(PROPS)
    return {
        (name[graph.types[s]], RELATIONS[r], name[graph.types[d]])
        for s, d, r in zip(graph.src, graph.dst, graph.rel)
    }


def test_syntax_tree_has_a_node_per_operator_and_an_edge_per_operand_role():
    g = formula_graph(parse("(!a U (b | c)) ; e ; d"), PROPS)
    name = list(OPERATORS) + list(PROPS)
    assert name[g.types[0]] == "SEQ", "node 0 is the root"
    assert sorted(name[t] for t in g.types) == sorted(
        ["SEQ", "SEQ", "UNTIL", "NOT", "a", "ANYOF", "b", "c", "REACH", "e", "REACH", "d"]
    )
    assert edges(g) == {
        ("UNTIL", "seq-first", "SEQ"),
        ("SEQ", "seq-rest", "SEQ"),
        ("REACH", "seq-first", "SEQ"),
        ("REACH", "seq-rest", "SEQ"),
        ("NOT", "until-hold", "UNTIL"),
        ("a", "not-operand", "NOT"),
        ("ANYOF", "until-goal", "UNTIL"),
        ("b", "anyof-option", "ANYOF"),
        ("c", "anyof-option", "ANYOF"),
        ("e", "reach-goal", "REACH"),
        ("d", "reach-goal", "REACH"),
    }
    assert len(g.src) == g.n_nodes - 1, "a tree: every node but the root has one operator"
    choice = formula_graph(parse("(a ; b) | (c U d)"), PROPS)
    assert name[choice.types[0]] == "CHOICE"
    assert ("SEQ", "choice-option", "CHOICE") in edges(choice)
    assert ("UNTIL", "choice-option", "CHOICE") in edges(choice)
    assert [name[t] for t in formula_graph(TRUE, PROPS).types] == ["TRUE"]
    assert [name[t] for t in formula_graph(FALSE, PROPS).types] == ["FALSE"]


def test_unknown_propositions_are_refused():
    with pytest.raises(ValueError, match="not in this world"):
        formula_graph(parse("a ; zz"), PROPS)
    with pytest.raises(ValueError, match="not in this world"):
        token_ids(parse("a ; zz"), PROPS)


@pytest.mark.parametrize("encoder", [RGCNFormulaEncoder, GRUFormulaEncoder])
def test_embedding_changes_when_the_formula_progresses(encoder):
    torch.manual_seed(0)
    enc = encoder(PROPS)
    task = parse("(!a U (b | c)) ; e ; (!d U a)")
    after_b = progress(task, {"b"})
    assert after_b != task
    with torch.no_grad():
        out = enc([task, after_b, task])
    assert out.shape == (3, 32)
    assert not torch.allclose(out[0], out[1], atol=1e-4)
    assert torch.equal(out[0], out[2]), "a repeated formula is encoded once, identically"


@pytest.mark.parametrize("encoder", [RGCNFormulaEncoder, GRUFormulaEncoder])
def test_embedding_does_not_depend_on_the_rest_of_the_batch(encoder):
    torch.manual_seed(0)
    enc = encoder(PROPS)
    small, big = parse("a"), parse("(a ; b ; !c) | (d U e) | (c ; (b | e) ; a ; d)")
    with torch.no_grad():
        alone = enc([small])
        batched = enc([big, small, TRUE])
    torch.testing.assert_close(alone[0], batched[1], rtol=0, atol=1e-6)


def rgcn_by_the_equation(enc: RGCNFormulaEncoder, formula) -> torch.Tensor:
    """The docstring's update, edge by edge, for one formula: the reference for the batched
    implementation."""
    g = formula_graph(formula, PROPS)
    h0 = enc.embed(torch.as_tensor(g.types))
    h = h0
    for _ in range(enc.steps):
        x = torch.cat([h, h0], dim=1)
        m = [x[i] @ enc.weight[:, len(RELATIONS)] + enc.bias for i in range(g.n_nodes)]
        for j, i, r in zip(g.src, g.dst, g.rel):
            m[i] = m[i] + x[j] @ enc.weight[:, r]
        h = torch.tanh(torch.stack(m))
    return enc.readout(h[0])


def test_rgcn_batch_computes_the_equation():
    torch.manual_seed(0)
    enc = RGCNFormulaEncoder(PROPS, steps=4)
    tasks = [parse("(!a U (b | c)) ; e ; (!d U a)"), TRUE, parse("(a ; b) | (c ; !d)"), parse("e")]
    with torch.no_grad():
        batched = enc(tasks)
        for k, task in enumerate(tasks):
            torch.testing.assert_close(batched[k], rgcn_by_the_equation(enc, task))


def test_rgcn_reads_the_order_of_a_sequence():
    torch.manual_seed(0)
    enc = RGCNFormulaEncoder(PROPS, steps=8)
    with torch.no_grad():
        ab, ba = enc([parse("a ; b"), parse("b ; a")])
    assert not torch.allclose(ab, ba, atol=1e-4)


def test_rgcn_root_hears_every_relation_within_its_depth():
    # the deepest leaves (b, c under ANYOF under UNTIL under SEQ) are 3 edges from the root
    enc = RGCNFormulaEncoder(PROPS, steps=3)
    enc([parse("(!a U (b | c)) ; e"), parse("(a ; b) | (c ; d)")]).sum().backward()
    grad = enc.weight.grad.abs().sum(dim=(0, 2))  # per relation (and the self loop)
    used = ["seq-first", "seq-rest", "until-hold", "until-goal", "anyof-option", "not-operand"]
    used += ["reach-goal", "choice-option"]
    for rel in used:
        assert grad[RELATIONS.index(rel)] > 0, rel


@settings(max_examples=300, deadline=None)
@given(formulas_and_constants)
def test_tokens_round_trip(formula):
    tokens = tokenize(formula)
    assert set(tokens) <= {"(", ")", ";", "|", "!", "U", "true", "false", *ALPHABET}
    assert parse(detokenize(tokens)) == formula
    assert len(token_ids(formula, ALPHABET)) == len(tokens)


def test_tokens_of_an_example():
    f = parse("(!a U (b | c)) ; e")
    assert tokenize(f) == ["(", "!", "a", "U", "(", "b", "|", "c", ")", ")", ";", "e"]
    assert detokenize(tokenize(f)) == "(!a U (b | c)) ; e"
    assert tokenize(TRUE) == ["true"]
    # SYMBOLS ( ) ; | ! U true false are 0-7, then the propositions a-e are 8-12
    assert token_ids(f, PROPS).tolist() == [0, 4, 8, 5, 0, 9, 3, 10, 1, 1, 2, 12]
