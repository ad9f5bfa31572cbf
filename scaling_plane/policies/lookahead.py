"""`Lookahead`: DiagonalScale searching several steps ahead (receding horizon)."""

from __future__ import annotations

import numpy as np

from ..model.surfaces import Plane
from .base import Decide, OnlinePolicy, Plan
from .local_search import DIAGONAL, _candidates
from .search_rule import choose


class Lookahead(OnlinePolicy):
    """DiagonalScale that searches `depth` steps of neighbour moves ahead (receding horizon).

    Each decision takes the first move of the path that minimises the sum of adjusted
    objectives (F + move penalty) over the horizon, with every step of the path
    feasible. The future comes from a forecast: "persistence" (the current intensity
    holds) or "oracle" (the true next intensities; the last one holds past the end).
    If no path stays feasible that far, it plans a shorter horizon, and with no
    feasible neighbour at all it takes DiagonalScale's scale-up fallback. Depth 1 is
    DiagonalScale itself.
    """

    def __init__(self, key: str, label: str, forecast: str, depth: int | None = None):
        self.key, self.label, self.forecast, self.depth = key, label, forecast, depth

    def horizon(self, plane: Plane) -> int:
        return self.depth or plane.scenario.policies.lookahead_depth

    compiled = True

    def reference_step_seconds(self, plane: Plane) -> float:
        # each step evaluates the whole plane and relaxes it once per level (scripts/benchmark.py)
        return 20e-6 + 1.5e-7 * plane.nodes.size * self.horizon(plane)

    def run_compiled(self, plane: Plane, intensities: np.ndarray, start: int) -> Plan:
        from . import _kernels

        k = self.horizon(plane)
        if k == 1:
            return DIAGONAL.run_compiled(plane, intensities, start)
        x = np.asarray(intensities, dtype=float)
        cand, valid, penalty, fallback = _candidates(plane, True, True)
        out = _kernels.outputs(len(x))
        _kernels.lookahead(cand, valid, penalty, fallback, x, self.forecast == "oracle", k,
                           _kernels.latency_code(plane.latency_model), _kernels.surface_rows(plane),
                           _kernels.scalars(plane), float(plane.scenario.control.hysteresis), start, *plane.shape,
                           *_kernels.delays(plane, start)[2:], *out)
        return Plan(*out)

    def controller(self, plane: Plane, intensities: np.ndarray) -> Decide:
        k = self.horizon(plane)
        if k == 1:
            return DIAGONAL.controller(plane, intensities)
        cand, valid, penalty, fallback = _candidates(plane, True, True)
        xs = np.asarray(intensities, dtype=float)
        configs = np.arange(cand.shape[0])
        eps = plane.scenario.control.hysteresis
        cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}

        def step_values(t: int):
            """F and feasibility of every configuration at step t (clamped to the trace)."""
            t = min(t, len(xs) - 1)
            if t not in cache:
                ev = plane.evaluate(configs, xs[t])
                cache[t] = (ev.objective[cand] + penalty, valid & ev.feasible[cand])
            return cache[t]

        def decide(t: int, s: int) -> int:
            for key in [key for key in cache if key < t]:
                del cache[key]
            for horizon in range(k, 0, -1):
                ahead = [t + d if self.forecast == "oracle" else t for d in range(horizon)]
                value = np.zeros(len(configs))
                for d in reversed(range(horizon)):
                    score, ok = step_values(ahead[d])
                    q = np.where(ok, score + value[cand], np.inf)  # (states, candidates)
                    value = q.min(axis=1)
                chosen = choose(s, cand[s].tolist(), q[s].tolist(), eps)
                if chosen >= 0:
                    return chosen
            return int(fallback[s])

        return decide


LOOKAHEAD = Lookahead("lookahead", "Lookahead (persistence)", forecast="persistence")
LOOKAHEAD_ORACLE = Lookahead("lookahead_oracle", "Lookahead (oracle)", forecast="oracle")
