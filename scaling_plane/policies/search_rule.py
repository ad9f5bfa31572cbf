"""The local search's rule, written once: how a neighbour is scored and which one is chosen.

DiagonalScale and its one-axis baselines (local_search.py), the lookahead at its root
(lookahead.py), the "why this move" explanation (`LocalSearch.explain`) and the compiled
kernels (`_kernels`, which compile these same functions with numba) all call these two
functions, so the rule cannot drift between them. Both are plain Python in the subset
numba compiles: no numpy calls, no objects, a loop over the candidates.
"""

from __future__ import annotations

INFEASIBLE = float("inf")
"""The score of a candidate that breaks an SLA limit, or is off the plane."""


def static_score(static, slope, intensity):
    """A candidate's score under static latency: its adjusted objective F0 + R (the part that does
    not depend on load, move penalty included) plus the intensity times F's slope in it. Works on
    numbers and on numpy arrays alike, with the same floating-point operations in the same order."""
    return static + intensity * slope


def choose(serving, candidates, scores, hysteresis):
    """The configuration the local search moves to from `serving`, or -1 if no candidate is feasible.

    `candidates` are the neighbours in tie-break order (cost, then nodes, then tier), `scores`
    their scores (F + R; `INFEASIBLE` for a candidate that breaks a limit or lies off the plane).
    The first minimum wins, so ties go to the earliest. With hysteresis eps > 0 the search stays
    put unless the best beats staying by more than eps (a gain of exactly eps stays, as
    `Control.hysteresis` says; staying counts only when it is feasible).
    The first entry equal to `serving` is taken as staying: callers list the valid candidates
    first (the off-plane ones, clipped onto the plane, come after every valid one).
    """
    best, best_score, stay_score, stay_seen = -1, INFEASIBLE, INFEASIBLE, False
    for k in range(len(candidates)):
        candidate, score = candidates[k], scores[k]
        if candidate == serving and not stay_seen:
            stay_score, stay_seen = score, True
        if score < best_score:
            best, best_score = candidate, score
    if best >= 0 and hysteresis != 0.0 and best != serving and best_score >= stay_score - hysteresis:
        return serving
    return best
