"""The arcs of a TopoJSON topology read in one pass (`_flat_arcs`) equal those read arc by arc,
and every arc the one pass does not take is left to the per-arc checks, which name it."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

from pmcdt.io.topojson import _COORD_LIMIT, _arc_problem, _Arcs, _flat_arcs

BIG = 2**53
numbers = st.one_of(st.integers(-1000, 1000), st.integers(-2**62, 2**62),
                    st.sampled_from([BIG - 1, BIG, -BIG, 2**63, 2**70]),
                    st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
                    st.just("1"))
positions = st.one_of(st.lists(st.integers(-1000, 1000), min_size=2, max_size=2),
                      st.lists(numbers, min_size=0, max_size=3))
arcs = st.lists(st.lists(positions, min_size=0, max_size=6), min_size=0, max_size=5)


def _per_arc(topo: dict, quantized: bool) -> list:
    return _Arcs(topo, quantized).arcs


@settings(max_examples=examples(400), deadline=None)
@given(arcs, st.booleans())
def test_one_pass_equals_arc_by_arc_or_leaves_it_to_the_checks(a, quantized):
    flat = _flat_arcs(a, quantized)
    if flat is None:
        return  # the per-arc checks decide: test_slow_path_cases
    problems = [_arc_problem(x, quantized) for x in a]
    assert problems == [None] * len(a)  # the one pass takes only well-formed arcs
    got = _Arcs({"arcs": a}, quantized, flat).arcs
    want = _per_arc({"arcs": a}, quantized)
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert g.dtype == w.dtype and np.array_equal(g, w)
        assert (np.abs(g.astype(np.float64)) < _COORD_LIMIT).all()


@settings(max_examples=examples(200), deadline=None)
@given(st.lists(st.lists(st.lists(st.integers(-1000, 1000), min_size=2, max_size=2),
                         min_size=1, max_size=8), min_size=1, max_size=6), st.booleans())
def test_well_formed_arcs_take_the_one_pass(a, quantized):
    flat = _flat_arcs(a, quantized)
    assert flat is not None
    for g, w in zip(_Arcs({"arcs": a}, quantized, flat).arcs, _per_arc({"arcs": a}, quantized),
                    strict=True):
        assert np.array_equal(g, w)


def test_slow_path_cases():
    # Sums that wrap int64: refused by the one pass, named by the per-arc check.
    wrap = [[[2**53 - 1, 0]] * 2048]
    assert _flat_arcs(wrap, True) is None
    assert "2^53" in _arc_problem(wrap[0], True)
    assert _flat_arcs([[[1, 2], [True, 3]]], True) is None  # a bool is no number
    assert _flat_arcs([[]], True) is None and _arc_problem([], True)
    assert _flat_arcs([[[1.5, 2.0]]], True) is None and "not an integer" in _arc_problem(
        [[1.5, 2.0]], True)
    assert _flat_arcs([[[1, 2, 3]]], True) is None and _arc_problem([[1, 2, 3]], True) is None
