"""The guided tour's steps: the paper's argument in seven predictions, each checked against the model.

Each step names the scenario it runs on (a bundled preset plus a few changes), the chart
that goes with it, a question and either three answers to pick from or a cell of the plane
to click. The right answer is never written down: `Step.answer` computes it from the
scenario and its runs, so a change to a preset or a policy that changes the story changes
the answer with it (and tests/pages/test_tour.py notices when the explanation no longer fits).

Pure: the dashboard's Tour page (pages/tour.py) draws it; tests walk it without one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..model.scenario import Scenario, load_preset
from ..model.surfaces import Plane
from .simulate import PolicyRun, simulate
from .sweep import SweepResult, sweep


@dataclass(frozen=True)
class Context:
    """What a step's answer and texts are computed from."""

    scenario: Scenario
    plane: Plane
    runs: dict[str, PolicyRun]
    sweep: SweepResult | None = None


@dataclass(frozen=True)
class Step:
    title: str
    setup: str  # what the learner is looking at, before the question
    question: str
    chart: str  # which figure the page draws (see pages/tour.py CHARTS)
    preset: str
    changes: Callable[[Scenario], Scenario]
    answer: Callable[[Context], int]  # index into choices, or a flat cell of the plane when choices is empty
    explain: Callable[[Context], str]
    choices: Callable[[Context], list[str]] = field(default=lambda c: [])
    sweep_axis: str | None = None  # a one-parameter sweep the chart and the answer need

    @property
    def clicks_a_cell(self) -> bool:
        return self.chart == "pick_cell"

    def scenario(self) -> Scenario:
        return self.changes(load_preset(self.preset)).updated(name=f"tour: {self.title.lower()}")

    def context(self) -> Context:
        scenario = self.scenario()
        plane = Plane(scenario)
        result = sweep(scenario, self.sweep_axis, policies=("diagonal",)) if self.sweep_axis else None
        return Context(scenario, plane, simulate(scenario, plane=plane, regret_against_optimum=False), result)


def _policies(*keys: str) -> Callable[[Scenario], Scenario]:
    return lambda s: s.updated(policies={**s.policies.model_dump(), "compare": list(keys)})


def _peak(c: Context) -> float:
    return float(max(c.scenario.workload.intensities))


def violations(c: Context, key: str) -> int:
    return int(c.runs[key].summary["sla_violations"])


# ------------------------------------------------------------------ 1: one axis at a time
def _one_axis_answer(c: Context) -> int:
    steps = c.runs["horizontal"].steps
    at_peak = steps["intensity"] == _peak(c)
    tiers = set(steps["tier"])
    if len(tiers) > 1:
        return 2
    return 1 if (steps["latency_violation"] | steps["throughput_violation"])[at_peak].any() else 0


def _one_axis_explain(c: Context) -> str:
    h, v = violations(c, "horizontal"), violations(c, "vertical")
    top = int(c.runs["horizontal"].steps["nodes"].max())
    return (f"Horizontal-only climbs to {top} medium nodes and still falls short: it violates the SLA on {h} of "
            f"{len(c.scenario.workload.intensities)} steps. Each node added brings less than the one before "
            f"(diminishing returns, omega = {c.scenario.coefficients.omega:g}), and the policy may not change the tier. "
            f"Vertical-only has the opposite limit, a fixed node count, and violates on {v} steps.")


# ------------------------------------------------------------------ 2: the plane and its surfaces
def _latency_cells(c: Context) -> list[int]:
    """Three cells to choose from: the lowest latency, and the two other corners' best guesses."""
    lat = c.plane.latency.ravel()
    best = int(np.argmin(lat))
    n_h, n_v = c.plane.shape
    corners = [0 * n_v + n_v - 1, (n_h - 1) * n_v + n_v - 1, (n_h - 1) * n_v]  # 1 x largest, most x largest, most x smallest
    return list(dict.fromkeys([*[x for x in corners if x != best][:2], best]))[:3]


def _surface_choices(c: Context) -> list[str]:
    return [c.plane.label(x) for x in sorted(_latency_cells(c))]


def _surface_answer(c: Context) -> int:
    cells = sorted(_latency_cells(c))
    return cells.index(int(np.argmin(c.plane.latency.ravel())))


def _surface_explain(c: Context) -> str:
    best = int(np.argmin(c.plane.latency.ravel()))
    i, _ = divmod(best, c.plane.shape[1])
    return (f"The lowest latency is at {c.plane.label(best)}. Latency is a node's own latency, which falls as the tier "
            "grows, plus coordination latency, which grows with every node added (eta ln H + mu H^theta). "
            "Cost rises along both axes, so every cell trades one against the other: that trade-off is the plane.")


# ------------------------------------------------------------------ 3: the SLA makes the best cell infeasible
SLA_CHOICES = ["Yes: it meets the SLA", "No: its throughput is too low for the load",
               "No: its latency is above the limit"]


def _sla_answer(c: Context) -> int:
    step = c.plane.at(_peak(c))
    best, _ = c.plane.optima(_peak(c))
    if step.feasible.ravel()[best]:
        return 0
    return 1 if not step.throughput_ok.ravel()[best] else 2


def _sla_explain(c: Context) -> str:
    best, feasible = c.plane.optima(_peak(c))
    text = (f"At the peak (intensity {_peak(c):g}) the lowest objective F is at {c.plane.label(best)}, but it "
            f"{'meets' if feasible == best else 'breaks'} the SLA. ")
    if feasible is not None and feasible != best:
        text += (f"The best configuration a policy may actually use is {c.plane.label(feasible)}: the SLA cuts the "
                 "cheapest corner out of the plane, and a policy must pay to leave it.")
    return text


# ------------------------------------------------------------------ 4: a diagonal move
def diagonal_step(c: Context) -> int:
    """The first step after the first at which DiagonalScale makes a diagonal move (nodes and tier at once)."""
    moves = c.runs["diagonal"].steps["move"].to_numpy()
    found = np.flatnonzero(moves[1:] == "diagonal") + 1
    return int(found[0]) if found.size else 1


def previous_cell(c: Context) -> int:
    t = diagonal_step(c)
    sc = c.scenario
    return int(c.runs["diagonal"].states[t - 1]) if t else c.plane.index(sc.control.start_nodes, sc.control.start_tier)


def _diagonal_answer(c: Context) -> int:
    return int(c.runs["diagonal"].states[diagonal_step(c)])


def _diagonal_explain(c: Context) -> str:
    t, before, after = diagonal_step(c), previous_cell(c), _diagonal_answer(c)
    (i0, j0), (i1, j1) = divmod(before, c.plane.shape[1]), divmod(after, c.plane.shape[1])
    nodes, tier = ("fewer" if i1 < i0 else "more"), ("bigger" if j1 > j0 else "smaller")
    return (f"At step {t} (load {c.scenario.workload.intensities[t]:g}) DiagonalScale weighs every neighbour of "
            f"{c.plane.label(before)} one position away, on either axis or both, scoring each by F plus the cost of "
            f"the move, and takes {c.plane.label(after)}: {nodes} nodes of a {tier} tier in one step, a diagonal move. "
            "A policy held to one axis would need two steps, or could not get there at all.")


# ------------------------------------------------------------------ 5: what the optimum knows
OPTIMUM_CHOICES = ["It may use a bigger tier than DiagonalScale can reach",
                   "It knows the whole trace, so it jumps straight to a big enough cell as the spike arrives",
                   "It ignores the SLA during the spike"]


def _optimum_answer(c: Context) -> int:
    big_enough = violations(c, "optimum") == 0
    same_plane = set(c.runs["optimum"].steps["tier"]) <= set(c.scenario.tier_names)
    return 1 if big_enough and same_plane else 0


def _optimum_explain(c: Context) -> str:
    d, o = violations(c, "diagonal"), violations(c, "optimum")
    return (f"DiagonalScale violates on {d} steps, the offline optimum on {o}. Both use the same cells; the optimum "
            "simply knows every future step and may move anywhere at once, so it is already large enough when the "
            f"spike lands. DiagonalScale sees only the present and climbs one neighbour at a time, waiting "
            f"{c.scenario.control.horizontal_delay} step(s) for nodes and {c.scenario.control.vertical_delay} for a "
            "new tier. Lookahead (oracle) is the online middle ground: it sees a few steps ahead.")


# ------------------------------------------------------------------ 6: what if
WHATIF_CHOICES = ["They rise: it runs leaner and is caught out by rises in load more often",
                  "They fall: it has more money to spend on headroom",
                  "They stay the same: the SLA decides, not the weights"]


def _whatif_counts(c: Context) -> tuple[int, int]:
    rows = c.sweep.frame[c.sweep.frame.policy == "diagonal"]
    return int(rows["sla_violations"].iloc[0]), int(rows["sla_violations"].iloc[-1])


def _whatif_answer(c: Context) -> int:
    low, high = _whatif_counts(c)
    return 0 if high > low else 1 if high < low else 2


def _whatif_explain(c: Context) -> str:
    low, high = _whatif_counts(c)
    axis = c.sweep.spec.x
    return (f"From beta = {axis.low:g} to {axis.high:g} DiagonalScale's SLA violations go from {low} to {high}. "
            "The weights say what a violation is worth against a dollar: with cost weighing more, the policy keeps "
            "less headroom and each rise in load (with a one-step delay to provision) catches it short. The What if "
            "page sweeps any two parameters like this.")


STEPS: tuple[Step, ...] = (
    Step("One axis at a time",
         "The paper's setup: four tiers, one to eight nodes, a staircase of load. Two policies that may each move "
         "along one axis only: Horizontal-only adds or removes nodes on the medium tier, Vertical-only changes the "
         "tier of its two nodes.",
         "At the top of the staircase, what happens to Horizontal-only?",
         "policy_trajectories", "paper", _policies("horizontal", "vertical"),
         _one_axis_answer, _one_axis_explain,
         lambda c: ["It adds nodes and meets the SLA", "It runs out of room and violates the SLA at the peak",
                    "It switches to a bigger tier"]),
    Step("The plane and its surfaces",
         "Every cell of the plane is a cluster: a node count H (rows) of one tier V (columns). Each has a price, "
         "a capacity and a latency. The heatmap shows latency.",
         "Which of these three clusters has the lowest latency?",
         "latency_heatmap", "paper", lambda s: s, _surface_answer, _surface_explain, _surface_choices),
    Step("The SLA makes the best cell infeasible",
         "The objective F adds up latency, cost and coordination, and subtracts a reward for throughput; lower is "
         "better. The heatmap shows F at the peak of the trace.",
         "Is the cell with the lowest F allowed at the peak?",
         "objective_heatmap", "paper", lambda s: s, _sla_answer, _sla_explain, lambda c: SLA_CHOICES),
    Step("A diagonal move",
         "At each step DiagonalScale moves to the best neighbour one position away (on either axis or both) that "
         "meets the SLA, or stays. The heatmap shows which cells meet the SLA at this step; the ring marks where "
         "DiagonalScale is now.",
         "Click the cell DiagonalScale will move to next.",
         "pick_cell", "paper", _policies("diagonal", "horizontal", "vertical"), _diagonal_answer, _diagonal_explain),
    Step("What the optimum knows that an online policy does not",
         "A flash crowd: load jumps fivefold without warning. Adding nodes takes a step to take effect and a new tier "
         "two. The chart shows each policy's capacity against the load it must carry.",
         "DiagonalScale violates the SLA during the spike; the offline optimum does not. How?",
         "throughput_over_time", "flash-crowd", _policies("diagonal", "lookahead_oracle", "optimum"),
         _optimum_answer, _optimum_explain, lambda c: OPTIMUM_CHOICES),
    Step("What if",
         "An M/M/c cluster on AWS m6i instances with a noisy daily load; a new node takes a step to join. The weight "
         "beta says how much a dollar per hour counts in the objective. The chart sweeps beta.",
         "Make cost weigh more (raise beta): what happens to DiagonalScale's SLA violations?",
         "sweep_lines", "queueing", _policies("diagonal"), _whatif_answer, _whatif_explain,
         lambda c: WHATIF_CHOICES, sweep_axis="weights.beta=1:19:8"),
)


def step_index(text: str | None) -> int:
    """The 0-based step a link's `tour` parameter (1-based) opens; the first for anything else."""
    try:
        n = int(str(text))
    except ValueError:
        return 0
    return n - 1 if 1 <= n <= len(STEPS) else 0
