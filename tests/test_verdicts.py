"""The reproduction's verdict standard: the part-share rule, the paired test (cross-checked against an
exact enumeration written here), and the comparison rule."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from topotrack.experiments.verdicts import (
    ALPHA,
    GOOD_FACTOR,
    MARKED_FACTOR,
    PANELS,
    SAME_REL,
    compare,
    good,
    markedly_best,
    min_seeds,
    not_compared,
    not_worse,
    on_line_share,
    part,
    verdict,
)


@given(st.lists(st.booleans(), min_size=1, max_size=12))
def test_verdict_follows_the_share_of_parts_that_hold(held):
    v = verdict("best", [part(f"p{k}", h) for k, h in enumerate(held)])
    share = sum(held) / len(held)
    assert v.agree == ("yes" if share == 1 else "partly" if share >= 0.5 else "no")
    assert f"{sum(held)} of {len(held)} parts hold" in v.rule and v.rule.endswith("< half → no)")
    assert v.summary == f"best: {sum(held)} of {len(held)} parts hold"


def test_a_claim_needs_parts_and_n_a_says_why():
    with pytest.raises(ValueError):
        verdict("best", [])
    v = not_compared("the thesis gives no number")
    assert v.agree == "n/a" and v.rule == "no verdict: the thesis gives no number"


def _exact_signed_rank_p(d: np.ndarray) -> float:
    """One-sided p of the signed-rank statistic by enumerating every sign pattern (no ties, no zeros)."""
    ranks = np.argsort(np.argsort(np.abs(d))) + 1
    observed = ranks[d > 0].sum()
    total = [sum(r for r, s in zip(ranks, signs) if s) for signs in itertools.product((0, 1), repeat=len(d))]
    return float(np.mean(np.array(total) >= observed))


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-1, 1, allow_nan=False), min_size=5, max_size=9, unique=True).filter(
        lambda v: all(abs(x) > 1e-6 for x in v) and len({round(abs(x), 9) for x in v}) == len(v)
    ),
    st.floats(0.1, 2.0),
)
def test_not_worse_is_the_exact_one_sided_signed_rank_test(d, shift):
    """A row is dropped exactly when the enumerated p of its paired differences is below α."""
    base = np.linspace(1.0, 2.0, len(d)) + shift
    block = np.stack([base, base + np.asarray(d)])
    keep = not_worse(block)
    best = int(np.argmin(block.mean(axis=1)))
    other = 1 - best
    p = _exact_signed_rank_p(block[other] - block[best])
    assert (other in keep) == (p >= ALPHA)
    assert best in keep


def test_not_worse_needs_enough_seeds_to_reject():
    rng = np.random.default_rng(3)
    good = rng.uniform(1.0, 2.0, 20)
    block = np.stack([good, good + 0.5, good + rng.normal(0, 1e-3, 20)])
    assert not_worse(block) == [0, 2]
    # four seeds: the smallest one-sided p is 1/16 > 0.05, nothing can be rejected
    assert not_worse(block[:, :4]) == [0, 1, 2]


def test_compare_treats_close_noise_free_numbers_as_the_same():
    assert compare(0.0519, 0.0514) == 0  # the rose's 0.1 vs 0.2 m aid points
    assert compare(0.0, 0.0295) == -1 and compare(14.5, 9.9) == 1
    assert compare(1.0, 1.0 + 0.99 * SAME_REL) == 0 and compare(1.0, 1.0 + 2 * SAME_REL) == -1
    assert compare(float("nan"), 1.0) == 0


def test_on_line_share_uses_the_thesis_threshold():
    assert on_line_share([0.005, 0.01, 0.0101, 0.5]) == 0.5


def test_min_seeds_is_where_the_smallest_signed_rank_p_drops_below_alpha():
    n = min_seeds()
    assert 2.0**-n < ALPHA <= 2.0 ** -(n - 1)
    # checked on data: n seeds all worse by the same sign can be rejected, n - 1 cannot
    base = np.linspace(1.0, 2.0, n)
    block = np.stack([base, base + np.linspace(0.1, 0.5, n)])
    assert not_worse(block) == [0] and not_worse(block[:, : n - 1]) == [0, 1]


@pytest.mark.parametrize("kinds", ["best", "better", ("good", "best")])
def test_a_significance_claim_on_too_few_seeds_is_n_a(kinds):
    parts = [part("5 best", True, panel="eq. 4.1"), part("5 best", False, panel="max error")]
    v = verdict(kinds, parts, n_seeds=min_seeds() - 1)
    assert v.agree == "n/a" and v.rule.startswith("too few seeds: ") and v.summary == "n/a (too few seeds)"
    assert verdict(kinds, parts, n_seeds=min_seeds()).agree == "partly"
    assert v.panels == ("eq. 4.1", "max error")


def test_rules_without_a_test_decide_on_any_seed_count():
    parts = [part("a", True), part("b", True)]
    for kinds in ("top-k", "good", "on-line", ("good", "markedly")):
        assert verdict(kinds, parts, n_seeds=2).agree == "yes"


def test_a_part_names_its_panel_and_refuses_an_unknown_one():
    assert part("10 good", True, panel="max error").claim == "10 good (max error)"
    assert set(PANELS) == {"eq. 4.1", "max error"}
    with pytest.raises(ValueError, match="unknown panel"):
        part("x", True, panel="median")


@given(st.dictionaries(st.integers(0, 20), st.floats(1e-6, 1e3), min_size=2, max_size=10), st.data())
def test_good_is_a_tolerance_around_the_lowest_mean(means, data):
    k = data.draw(st.sampled_from(sorted(means)))
    lo = min(means.values())
    assert good(means, k) == (means[k] <= GOOD_FACTOR * lo)
    best = min(means, key=means.get)
    assert good(means, best)
    # markedly best implies best, and every other is beyond the marked factor
    if markedly_best(means, k):
        assert means[k] == lo and all(v >= MARKED_FACTOR * lo for j, v in means.items() if j != k)


def test_good_and_markedly_on_constructed_sweeps():
    # 20 paired seeds make a 3 % gap significant; "good" tolerates it, "markedly" does not call it marked
    means = {5.0: 1.00, 10.0: 1.03, 12.0: 1.40}
    assert good(means, 10.0) and not good(means, 12.0)
    assert not markedly_best(means, 5.0)
    assert markedly_best({0.0: 2.0, 0.5: 1.6, 1.0: 1.0}, 1.0)
    assert not markedly_best({0.0: 2.0, 0.5: 1.6, 1.0: 1.0}, 0.5)
