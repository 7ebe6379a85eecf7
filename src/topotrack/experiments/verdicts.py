"""The one standard every verdict of the reproduction follows.

A claim of the thesis is split into *parts* — one per case it speaks of (each track, each fault
level) or per item it names (each weight pair of a "best pairs" list) — and each part is decided
by the rule of its kind, applied by code to the measured numbers:

``best``
    "X is best (or good)": X is in the set of values *not significantly worse* than the value
    with the lowest mean over seeds — a one-sided paired Wilcoxon signed-rank test over seeds
    (the same seed gives every value the same noise stream), α = :data:`ALPHA`, each value
    against the best, uncorrected.
``top-k``
    "the best k are A, B, …": each named item is among the k lowest means.
``on-line``
    a precision claim ("precise", "follows the line", "keeps the error under 0.01 m"): the
    maximum lateral error of the axle is at most :data:`ON_LINE_M` — the thesis' own
    definition of leaving the track (section 4.6: over 0.01 m the robot "saiu da pista"),
    applied to every precision claim, as the thesis states no other. A seeded case holds it when
    at least :data:`SEED_SHARE` of its seeds do; "not exactly" means over :data:`EXACT_M`.
``compare``
    "A is more precise / slower than B" on noise-free runs: A and B differ when the larger
    exceeds the smaller by more than :data:`SAME_REL` of it; closer numbers are the same.
``better``
    "A makes X better than B" on seeded runs paired by seed (the same seed gives A and B the same
    noise and jobs): A's values exceed B's by a one-sided paired Wilcoxon signed-rank test over
    seeds, α = :data:`ALPHA` (higher is better; :func:`better`).
``near-edge``
    "close to the edge of the track": the median maximum error within a factor
    :data:`EDGE_FACTOR` of the track's half-width :data:`ON_LINE_M`.
``least``
    a qualitative precision claim that does not name the line ("τ = l is precise", "followed the
    path successfully" judged by eye): the variant named has the least maximum error of the variants
    compared, by :func:`compare` (:func:`least`); the absolute :data:`ON_LINE_M` figure is shown
    beside, not used. Where a claim names the line, the ``on-line`` rule decides.
``good``
    "X is good" (or its opposite, "poor"): X's mean is within :data:`GOOD_FACTOR` of the lowest mean —
    a practical tolerance, not a test: 20 paired seeds make a 3–5 % difference significant, and
    the thesis calls a value good that is close to the best, not equal to it (:func:`good`).
``markedly``
    "X is markedly better" ("expressivamente melhor"): X has the lowest mean and every other
    value's mean is at least :data:`MARKED_FACTOR` times it (:func:`markedly_best`).

The thesis reads each sweep on two panels (Figs. 4.19–4.23, (a) the quadratic error of eq. 4.1 and
(b) the maximum error; §4.6 insists on the second): every ranking, best, good and markedly claim is
decided on both (:data:`PANELS`), one part per panel, so the verdict says which held where.

The significance rules (``best``, ``better``) cannot reject below :func:`min_seeds` seeds (the
smallest one-sided signed-rank p-value over n seeds is 2⁻ⁿ); a claim decided by one of them on
fewer seeds is ``n/a`` (too few seeds), not a verdict.

The claim's verdict follows from the share of its parts that hold: all → ``yes``, at least half
→ ``partly``, fewer than half → ``no``. Findings that are not claims of the thesis (our own
measurements, counts the thesis does not give) get ``n/a`` and say why.

>>> v = verdict("top-k", [part("(0;1)", True), part("(0,5;0,5)", False)])
>>> v.agree
'partly'
>>> compare(0.0519, 0.0514)  # 1 % apart: the same
0
>>> verdict("best", [part("5", True)], n_seeds=4).agree  # 2⁻⁴ > α: the test cannot reject
'n/a'
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

# Imported inside the functions that use them: for start-up time, scipy loads only when those functions run.

__all__ = [
    "ALPHA",
    "ON_LINE_M",
    "SEED_SHARE",
    "EXACT_M",
    "SAME_REL",
    "EDGE_FACTOR",
    "GOOD_FACTOR",
    "MARKED_FACTOR",
    "PANELS",
    "RULES",
    "SIGNIFICANCE_RULES",
    "Part",
    "Verdict",
    "part",
    "verdict",
    "not_compared",
    "not_worse",
    "better",
    "compare",
    "good",
    "least",
    "markedly_best",
    "min_seeds",
    "on_line_share",
    "STANDARD",
]

#: Significance level of the paired tests over seeds.
ALPHA = 0.05
#: A precision claim holds when the maximum lateral error is at most this [m]: the thesis' rule
#: (section 4.6, "se o erro ultrapassar 0,01m significa que o robô saiu da pista").
ON_LINE_M = 0.01
#: A seeded case holds a precision claim when at least this share of its seeds does.
SEED_SHARE = 0.9
#: "Not exactly": a maximum error above this [m].
EXACT_M = 0.001
#: Noise-free numbers differ when the larger exceeds the smaller by more than this share of it.
SAME_REL = 0.05
#: "Close to the edge": within this factor of the half-width ON_LINE_M, either side.
EDGE_FACTOR = 2.0

#: "Good": a mean within this factor of the lowest mean (the report's own "within" measure).
GOOD_FACTOR = 1.25
#: "Markedly better": every other mean at least this factor above the best one.
MARKED_FACTOR = 1.5
#: The two panels of the thesis' sweep figures: panel name → the metric (a column of the sweeps).
PANELS = {"eq. 4.1": "rms_error_m", "max error": "max_error_m"}
#: The rules decided by a paired test over seeds (:func:`min_seeds`).
SIGNIFICANCE_RULES = ("best", "better")

#: Each rule in words, as the report and ``results.json`` quote it.
RULES = {
    "best": f"best-value rule: the value named is not significantly worse than the lowest mean (one-sided "
    f"paired Wilcoxon signed-rank over seeds, α = {ALPHA:g})",
    "top-k": "ranking rule: each item named is among the k lowest means (k = the number named)",
    "on-line": f"precision rule: maximum lateral error ≤ {ON_LINE_M * 1000:g} mm (the thesis' 'left the track'), "
    f"in ≥ {SEED_SHARE:.0%} of the seeds of a seeded case; 'not exact' = over {EXACT_M * 1000:g} mm",
    "compare": f"comparison rule (noise-free runs): two numbers differ when they are more than {SAME_REL:.0%} apart",
    "near-edge": f"near-edge rule: median maximum error within ×{EDGE_FACTOR:g} of the {ON_LINE_M * 1000:g} mm "
    "half-width",
    "shape": "shape rule: each property named holds on Table 4.1 or its fit",
    "exact": "exactness rule: the number equals its exact reference to 1e-9 (a route's cost: scipy's; a wheel that "
    "stops: zero, relative to the other wheel)",
    "better": f"better rule: A's values exceed B's, seed by seed (one-sided paired Wilcoxon signed-rank over "
    f"seeds, α = {ALPHA:g})",
    "least": f"relative precision rule (noise-free runs): the variant named has the least maximum error of the "
    f"variants compared (the comparison rule's {SAME_REL:.0%}), the absolute {ON_LINE_M * 1000:g} mm shown "
    "beside",
    "good": f"good rule: the value's mean is within ×{GOOD_FACTOR:g} of the lowest mean ('poor': beyond it)",
    "markedly": f"markedly rule: the value has the lowest mean and every other mean is at least ×{MARKED_FACTOR:g} "
    "of it",
}

#: The standard in one paragraph, for the report.
STANDARD = (
    "A claim is split into parts (one per case it speaks of, or per item it names); each part is decided "
    "by the rule of its kind; the verdict is yes when every part holds, partly when at least half do, no "
    "when fewer than half do. A sweep's claim is decided on both of the thesis' panels (the eq. 4.1 error "
    "and the maximum error), one part per panel. Rules: " + "; ".join(RULES.values()) + ". A claim decided "
    "by a significance rule on fewer seeds than it needs to reject at α is n/a (too few seeds)."
)


@dataclass(frozen=True)
class Part:
    """One part of a claim: what it says, whether it holds, and the number that decided it."""

    claim: str
    held: bool
    evidence: str = ""
    panel: str = ""


@dataclass(frozen=True)
class Verdict:
    """``agree`` (yes / partly / no / n/a), ``rule``: the criterion that decided it, in words and numbers, and
    ``summary``: the same in a few words (the report's summary table)."""

    agree: str
    rule: str
    summary: str = ""
    kinds: tuple[str, ...] = ()
    panels: tuple[str, ...] = ()


def part(claim: str, held: bool, evidence: str = "", panel: str = "") -> Part:
    """One part; ``panel`` (a key of :data:`PANELS`) when it is decided on one panel of a sweep, named in the claim."""
    if panel and panel not in PANELS:
        raise ValueError(f"unknown panel {panel!r}; choose from {', '.join(PANELS)}")
    return Part(f"{claim} ({panel})" if panel else claim, bool(held), evidence, panel)


def min_seeds(alpha: float = ALPHA) -> int:
    """The fewest seeds with which a one-sided paired signed-rank test can reject at ``alpha``: its
    smallest p-value over n seeds is 2⁻ⁿ.

    >>> min_seeds(0.05)
    5
    """
    return int(math.floor(math.log2(1.0 / alpha))) + 1


def verdict(kind: str | Sequence[str], parts: Sequence[Part], n_seeds: int | None = None) -> Verdict:
    """The claim's verdict from its parts: all hold → yes, at least half → partly, fewer → no; ``n/a``
    (too few seeds) when a significance rule decides it on ``n_seeds`` < :func:`min_seeds`."""
    if not parts:
        raise ValueError("a claim needs at least one part")
    kinds = [kind] if isinstance(kind, str) else list(kind)
    held = sum(p.held for p in parts)
    agree = "yes" if held == len(parts) else ("partly" if 2 * held >= len(parts) else "no")
    detail = "; ".join(
        f"{p.claim}: {'holds' if p.held else 'fails'}{f' ({p.evidence})' if p.evidence else ''}" for p in parts
    )
    rule = (
        f"{' + '.join(RULES[k] for k in kinds)}. {held} of {len(parts)} parts hold — {detail} "
        f"→ {agree} (all → yes, ≥ half → partly, < half → no)"
    )
    summary = f"{' + '.join(kinds)}: {held} of {len(parts)} parts hold"
    panels = tuple(p for p in PANELS if any(q.panel == p for q in parts))
    if n_seeds is not None and n_seeds < min_seeds() and set(kinds) & set(SIGNIFICANCE_RULES):
        return Verdict(
            "n/a",
            f"too few seeds: {n_seeds} < {min_seeds()}, the fewest with which the paired test can "
            f"reject at α = {ALPHA:g} (indicatively: {rule})",
            "n/a (too few seeds)",
            tuple(kinds),
            panels,
        )
    return Verdict(agree, rule, summary, tuple(kinds), panels)


def not_compared(reason: str) -> Verdict:
    return Verdict("n/a", f"no verdict: {reason}", "not compared")


def not_worse(block: np.ndarray, alpha: float = ALPHA) -> list[int]:
    """Rows of ``block`` (values × seeds, lower is better) not significantly worse than the best.

    The best is the row of the lowest mean; every other row is compared with it seed by seed
    (one-sided Wilcoxon signed-rank test, H1: the row's errors are higher).

    >>> not_worse(np.array([[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
    ...                     [1.0, 2.0, 3.1, 4.0, 5.0, 6.0]]))
    [0, 2]
    """
    from scipy.stats import wilcoxon

    block = np.asarray(block, dtype=float)
    best = int(np.argmin(block.mean(axis=1)))
    keep = []
    for k in range(block.shape[0]):
        d = block[k] - block[best]
        if k == best or not np.any(d != 0):
            keep.append(k)
            continue
        if wilcoxon(d, alternative="greater").pvalue >= alpha:
            keep.append(k)
    return keep


def better(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray) -> float:
    """The one-sided p-value that ``a`` (one value per seed) exceeds ``b`` (the same seeds, in the same
    order): paired Wilcoxon signed-rank; 1.0 when no seed differs.

    >>> better([5.0, 6.0, 7.0, 8.0, 9.0, 10.0], [4.0, 5.0, 6.0, 7.0, 8.0, 9.0]) < 0.05
    True
    """
    from scipy.stats import wilcoxon

    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    if not np.any(d != 0):
        return 1.0
    return float(wilcoxon(d, alternative="greater").pvalue)


def good(means: dict, value) -> bool:
    """Is ``value``'s mean (``means``: value → mean, lower is better) within :data:`GOOD_FACTOR` of the lowest?

    >>> good({5: 1.0, 10: 1.2, 12: 1.3}, 10), good({5: 1.0, 10: 1.2, 12: 1.3}, 12)
    (True, False)
    """
    return means[value] <= GOOD_FACTOR * min(means.values())


def markedly_best(means: dict, value) -> bool:
    """Has ``value`` the lowest mean, with every other mean at least :data:`MARKED_FACTOR` times it?

    >>> markedly_best({0: 3.0, 1: 1.0, 0.9: 1.6}, 1), markedly_best({0: 3.0, 1: 1.0, 0.9: 1.4}, 1)
    (True, False)
    """
    others = [m for k, m in means.items() if k != value]
    return means[value] <= min(means.values()) and all(m >= MARKED_FACTOR * means[value] for m in others)


def least(values: dict, named) -> bool:
    """Is every value in ``named`` (keys of ``values``, lower is better) below every other, by :func:`compare`
    (a tie within the comparison tolerance does not count as less)?

    >>> least({"l": 0.0295, "2l": 0.06, "3l": 0.09}, ["l"]), least({"l": 0.0295, "2l": 0.0300}, ["l"])
    (True, False)
    """
    named = list(named) if isinstance(named, (list, tuple, set)) else [named]
    others = [v for k, v in values.items() if k not in named]
    return bool(others) and all(compare(values[k], o) < 0 for k in named for o in others)


def compare(a: float, b: float, rel: float = SAME_REL) -> int:
    """-1 when a < b, +1 when a > b, 0 when they are within ``rel`` of the smaller (noise-free runs)."""
    lo, hi = min(a, b), max(a, b)
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi - lo <= rel * abs(lo):
        return 0
    return -1 if a < b else 1


def on_line_share(max_error_m: Sequence[float] | np.ndarray) -> float:
    """The share of runs whose maximum error is within :data:`ON_LINE_M`."""
    a = np.asarray(max_error_m, dtype=float)
    return float(np.mean(a <= ON_LINE_M)) if a.size else math.nan
