"""Scaling policies: given the trace, which configuration serves each step.

A policy implements `plan`, returning one flat configuration index per step (see
`Plane.index`). The simulator measures whatever a policy plans, so new kinds of
policy (lookahead, an offline optimum, threshold rules) only need a `plan`.

The paper's three policies are one local search that differs only in which axes
it may move along: DiagonalScale moves on both, Horizontal-only on node counts,
Vertical-only on tiers.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np
import pandas as pd

from .surfaces import Plane, why_infeasible


class Policy(ABC):
    key: str
    label: str

    @abstractmethod
    def plan(self, plane: Plane, intensities: np.ndarray, start: int) -> np.ndarray:
        """Flat configuration index used at each step, starting from `start`."""

    def explain(self, plane: Plane, states: np.ndarray, intensities: np.ndarray) -> pd.DataFrame | None:
        """The candidates weighed at each decision (from states[t] at intensities[t]), one row
        per candidate with a `step` column, if the policy has such a notion."""
        return None


def move_kind(d_nodes, d_tier):
    """'hold', 'horizontal', 'vertical' or 'diagonal' for position changes on each axis."""
    d_nodes, d_tier = np.asarray(d_nodes) != 0, np.asarray(d_tier) != 0
    return np.select(
        [d_nodes & d_tier, d_nodes, d_tier], ["diagonal", "horizontal", "vertical"], "hold"
    )


class LocalSearch(Policy):
    """SLA-aware local search over the neighbours one position away on the allowed axes."""

    def __init__(self, key: str, label: str, move_nodes: bool, move_tiers: bool):
        self.key, self.label = key, label
        self.move_nodes, self.move_tiers = move_nodes, move_tiers

    def __repr__(self) -> str:
        return f"LocalSearch({self.key!r})"

    # -------------------------------------------------------------- candidates
    def candidates(self, plane: Plane):
        """Per configuration, its neighbours in tie-break order, with their scores' parts.

        Returns (cand, valid, penalty, fallback): cand and valid are (states, k) arrays,
        penalty the move penalty of each candidate, fallback the scale-up target used
        when no candidate is feasible.
        """
        return _candidates(plane, self.move_nodes, self.move_tiers)

    def plan(self, plane: Plane, intensities: np.ndarray, start: int) -> np.ndarray:
        table, fallback = _fast_table(plane, self.move_nodes, self.move_tiers)
        xs = np.asarray(intensities, dtype=float)
        needs = plane.capacity_needed(xs).tolist()
        out = [0] * len(xs)
        s = start
        inf = math.inf
        for t, x in enumerate(xs.tolist()):
            need = needs[t]
            best, best_score = -1, inf
            # Candidates come in tie-break order, so a strict < keeps the earliest on ties.
            for c, static, slope, thr in table[s]:
                if thr >= need:
                    score = static + x * slope
                    if score < best_score:
                        best, best_score = c, score
            s = best if best >= 0 else fallback[s]
            out[t] = s
        return np.asarray(out, dtype=np.int64)

    def explain(self, plane: Plane, states: np.ndarray, intensities: np.ndarray) -> pd.DataFrame:
        cand, valid, penalty, fallback = self.candidates(plane)
        states = np.asarray(states, dtype=np.int64)
        x = np.asarray(intensities, dtype=float)
        c, ok = cand[states], valid[states]  # (steps, k)
        pen = penalty[states]
        need = plane.capacity_needed(x)[:, None]
        flat = lambda a: a.ravel()[c]  # noqa: E731
        throughput = flat(plane.throughput)
        latency_ok = flat(plane.latency_ok)
        throughput_ok = throughput >= need
        feasible = latency_ok & throughput_ok
        objective = flat(plane.objective_static) + x[:, None] * flat(plane.objective_per_intensity)
        # the same sum, in the same order, as the step loop in `plan`
        score = (flat(plane.objective_static) + pen) + x[:, None] * flat(plane.objective_per_intensity)
        ranked = np.where(feasible & ok, score, np.inf)
        best = np.argmin(ranked, axis=1)  # candidates are in tie-break order: the first minimum wins
        any_feasible = np.isfinite(ranked[np.arange(len(states)), best])
        chosen = np.where(any_feasible, c[np.arange(len(states)), best], fallback[states])
        n_tiers = plane.shape[1]
        i0, j0 = np.divmod(states, n_tiers)
        i, j = np.divmod(c, n_tiers)
        why = why_infeasible(latency_ok, throughput_ok, plane.scenario.sla.max_latency, need)
        step = np.broadcast_to(np.arange(len(states))[:, None], c.shape)
        return pd.DataFrame(
            {
                "step": step[ok],
                "nodes": plane.node_counts[i[ok]].astype(int),
                "tier": np.array(plane.tier_names, dtype=object)[j[ok]],
                "move": move_kind((i - i0[:, None])[ok], (j - j0[:, None])[ok]),
                "latency": flat(plane.latency)[ok],
                "throughput": throughput[ok],
                "cost": flat(plane.cost)[ok],
                "coordination": (x[:, None] * flat(plane.coordination_per_intensity))[ok],
                "objective": objective[ok],
                "penalty": pen[ok],
                "score": np.where(feasible, score, np.nan)[ok],
                "feasible": feasible[ok],
                "why_infeasible": why[ok],
                "chosen": (c == chosen[:, None])[ok],
            }
        )


def _candidates(plane: Plane, move_nodes: bool, move_tiers: bool):
    n_nodes, n_tiers = plane.shape
    states = np.arange(n_nodes * n_tiers)
    i0, j0 = np.divmod(states, n_tiers)
    offsets = [(di, dj) for di in ((-1, 0, 1) if move_nodes else (0,)) for dj in ((-1, 0, 1) if move_tiers else (0,))]
    di = np.array([o[0] for o in offsets])
    dj = np.array([o[1] for o in offsets])
    i = i0[:, None] + di[None, :]
    j = j0[:, None] + dj[None, :]
    valid = (i >= 0) & (i < n_nodes) & (j >= 0) & (j < n_tiers)
    i_c, j_c = np.clip(i, 0, n_nodes - 1), np.clip(j, 0, n_tiers - 1)
    cand = i_c * n_tiers + j_c
    # sort each row by the global tie-break rank (cost, nodes, tier); invalid last
    rank = np.empty(n_nodes * n_tiers, dtype=np.int64)
    rank[plane.flat_order] = np.arange(n_nodes * n_tiers)
    key = np.where(valid, rank[cand], n_nodes * n_tiers + 1)
    order = np.argsort(key, axis=1, kind="stable")
    cand = np.take_along_axis(cand, order, axis=1)
    valid = np.take_along_axis(valid, order, axis=1)
    nodes = plane.node_counts
    ctrl = plane.scenario.control
    penalty = ctrl.node_move_penalty * np.abs(nodes[cand // n_tiers] - nodes[i0][:, None]) + (
        ctrl.tier_move_penalty * np.abs(cand % n_tiers - j0[:, None])
    )
    up_i = np.minimum(i0 + 1, n_nodes - 1) if move_nodes else i0
    up_j = np.minimum(j0 + 1, n_tiers - 1) if move_tiers else j0
    fallback = up_i * n_tiers + up_j
    return cand, valid, penalty, fallback


def _fast_table(plane: Plane, move_nodes: bool, move_tiers: bool):
    """Per state, the latency-feasible candidates as plain tuples for the step loop.

    Latency does not depend on the workload, so latency-infeasible candidates can
    never be chosen and are dropped once here rather than tested every step.
    """
    cand, valid, penalty, fallback = _candidates(plane, move_nodes, move_tiers)
    static = plane.objective_static.ravel()[cand] + penalty
    slope = plane.objective_per_intensity.ravel()[cand]
    thr = plane.throughput.ravel()[cand]
    keep = valid & plane.latency_ok.ravel()[cand]
    table = []
    for row in range(cand.shape[0]):
        k = keep[row]
        table.append(list(zip(cand[row][k].tolist(), static[row][k].tolist(), slope[row][k].tolist(), thr[row][k].tolist())))
    return table, fallback.tolist()


DIAGONAL = LocalSearch("diagonal", "DiagonalScale", move_nodes=True, move_tiers=True)
HORIZONTAL = LocalSearch("horizontal", "Horizontal-only", move_nodes=True, move_tiers=False)
VERTICAL = LocalSearch("vertical", "Vertical-only", move_nodes=False, move_tiers=True)

PAPER_POLICIES: tuple[Policy, ...] = (DIAGONAL, HORIZONTAL, VERTICAL)
POLICIES: dict[str, Policy] = {p.key: p for p in PAPER_POLICIES}
