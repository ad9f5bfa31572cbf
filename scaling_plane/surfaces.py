"""The closed-form surfaces over the Scaling Plane, vectorized over every (H, V).

Arrays are shaped (len(node_counts), len(tiers)): row i is node_counts[i], column j
is tiers[j]. Only the coordination cost K (through the write rate) and the
feasibility threshold depend on the step's workload; everything else is computed
once per scenario. K is linear in the intensity, so the objective is too:
F = objective_static + intensity * objective_per_intensity.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pandas as pd

from .scenario import Scenario


@dataclass(frozen=True)
class StepSurfaces:
    """The workload-dependent surfaces for one intensity."""

    intensity: float
    required_throughput: float  # lambda_req
    write_rate: float  # lambda_w
    coordination: np.ndarray  # K
    objective: np.ndarray  # F
    latency_ok: np.ndarray
    throughput_ok: np.ndarray

    @property
    def feasible(self) -> np.ndarray:
        return self.latency_ok & self.throughput_ok


def why_infeasible(latency_ok, throughput_ok, max_latency: float, needed) -> np.ndarray:
    """'' where feasible, else the broken limits; `needed` broadcasts against the flags."""
    lat = np.where(latency_ok, "", f"latency > {max_latency:g}")
    thr_text = np.vectorize(lambda v: f"throughput < {v:,.0f}", otypes=[str])(np.asarray(needed, dtype=float))
    thr = np.where(throughput_ok, "", thr_text)
    sep = np.where(~np.asarray(latency_ok) & ~np.asarray(throughput_ok), "; ", "")
    return np.char.add(np.char.add(lat.astype(str), sep), thr.astype(str))


class Plane:
    """The static surfaces of one scenario, and the workload-dependent ones on demand."""

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        co, w = scenario.coefficients, scenario.weights
        tiers = scenario.tiers
        self.node_counts = np.asarray(scenario.node_counts, dtype=float)
        self.tier_names = scenario.tier_names
        cpu = np.array([t.cpu for t in tiers])
        ram = np.array([t.ram_gb for t in tiers])
        bw = np.array([t.bandwidth_gbps for t in tiers])
        kiops = np.array([t.iops for t in tiers]) / 1000.0
        price = np.array([t.cost for t in tiers])

        h = self.node_counts[:, None]
        log_h = np.log(h)
        self.shape = (len(scenario.node_counts), len(tiers))
        self.nodes = np.broadcast_to(h, self.shape).copy()
        self.tier_index = np.broadcast_to(np.arange(len(tiers))[None, :], self.shape).copy()

        self.cost = h * price[None, :]
        self.node_latency = np.broadcast_to(
            (co.a / cpu + co.b / ram + co.c / bw + co.d / kiops)[None, :], self.shape
        ).copy()
        self.coordination_latency = np.broadcast_to(
            co.eta * log_h + co.mu * h**co.theta, self.shape
        ).copy()
        self.latency = self.node_latency + self.coordination_latency
        self.node_throughput = co.kappa * np.minimum.reduce([cpu, ram, bw, kiops])
        self.parallel_efficiency = 1.0 / (1.0 + co.omega * log_h)  # phi(H)
        self.throughput = h * self.node_throughput[None, :] * self.parallel_efficiency

        wl = scenario.workload
        # K per unit of intensity: rho * L_coord * lambda_w / T with lambda_w = x * tpi * (1 - r)
        self.coordination_per_intensity = (
            co.rho * self.coordination_latency * wl.throughput_per_intensity * (1 - wl.read_ratio)
        ) / self.throughput
        self.objective_static = w.alpha * self.latency + w.beta * self.cost - w.delta * self.throughput
        self.objective_per_intensity = w.gamma * self.coordination_per_intensity
        self.latency_ok = self.latency <= scenario.sla.max_latency

    # ------------------------------------------------------------------ per step
    def required_throughput(self, intensity):
        return np.asarray(intensity, dtype=float) * self.scenario.workload.throughput_per_intensity

    def capacity_needed(self, intensity):
        """Throughput a configuration must reach to be feasible: lambda_req x buffer."""
        return self.required_throughput(intensity) * self.scenario.sla.throughput_buffer

    def at(self, intensity: float) -> StepSurfaces:
        wl = self.scenario.workload
        req = float(self.required_throughput(intensity))
        return StepSurfaces(
            intensity=float(intensity),
            required_throughput=req,
            write_rate=req * (1 - wl.read_ratio),
            coordination=intensity * self.coordination_per_intensity,
            objective=self.objective_static + intensity * self.objective_per_intensity,
            latency_ok=self.latency_ok,
            throughput_ok=self.throughput >= self.capacity_needed(intensity),
        )

    # ------------------------------------------------------------------ helpers
    @cached_property
    def flat_order(self) -> np.ndarray:
        """Configuration indices sorted by the tie-break order: cost, then nodes, then tier."""
        return np.lexsort((self.tier_index.ravel(), self.nodes.ravel(), self.cost.ravel()))

    def index(self, nodes: int, tier: str) -> int:
        """Flat configuration index of (nodes, tier)."""
        i = self.scenario.node_counts.index(nodes)
        j = self.tier_names.index(tier)
        return i * self.shape[1] + j

    def label(self, flat: int) -> str:
        i, j = divmod(int(flat), self.shape[1])
        return f"{self.scenario.node_counts[i]} x {self.tier_names[j]}"

    def infeasibility_reason(self, step: StepSurfaces) -> np.ndarray:
        """A short text per cell: '' when feasible, else which limit it breaks."""
        return why_infeasible(step.latency_ok, step.throughput_ok, self.scenario.sla.max_latency,
                              self.capacity_needed(step.intensity))

    def to_frame(self, intensity: float) -> pd.DataFrame:
        """Every surface at one intensity, one row per configuration (tidy form)."""
        step = self.at(intensity)
        return pd.DataFrame(
            {
                "nodes": self.nodes.ravel().astype(int),
                "tier": np.array(self.tier_names)[self.tier_index.ravel()],
                "tier_index": self.tier_index.ravel(),
                "cost": self.cost.ravel(),
                "node_latency": self.node_latency.ravel(),
                "coordination_latency": self.coordination_latency.ravel(),
                "latency": self.latency.ravel(),
                "throughput": self.throughput.ravel(),
                "coordination": step.coordination.ravel(),
                "objective": step.objective.ravel(),
                "latency_ok": step.latency_ok.ravel(),
                "throughput_ok": step.throughput_ok.ravel(),
                "feasible": step.feasible.ravel(),
                "why_infeasible": self.infeasibility_reason(step).ravel(),
            }
        )

    def optima(self, intensity: float) -> tuple[int, int | None]:
        """Flat indices of the unconstrained minimum of F and of the best feasible F (None if none)."""
        step = self.at(intensity)
        f = step.objective.ravel()
        order = self.flat_order
        best = int(order[np.argmin(f[order])])
        feas = step.feasible.ravel()
        if not feas.any():
            return best, None
        masked = np.where(feas, f, np.inf)
        return best, int(order[np.argmin(masked[order])])
