"""A study's results: every trial as a table, the best within the budget, the front, the tuned
scenario, a Markdown report and the files a finished study writes.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd

from ...model.scenario import Scenario
from ...policies.catalog import POLICIES
from .scoring import REPORTED
from .settings import apply_settings
from .spec import TuneSpec
from .traces import TraceSet


def trials_frame(study, spec: TuneSpec) -> pd.DataFrame:
    """Every trial: number, state, settings, objective values, per-metric statistics, feasibility."""
    rows = []
    for t in study.get_trials(deepcopy=False):
        row = {"number": t.number, "state": t.state.name, **{d.key: t.params.get(d.key) for d in spec.space}}
        stats = t.user_attrs.get("stats", {})
        for k in ("traces", *(f"{m}_{s}" for m in REPORTED for s in ("mean", "std", "ci_low", "ci_high", "q"))):
            row[k] = stats.get(k)
        row["feasible"] = t.state.name == "COMPLETE" and stats["sla_violations_q"] <= spec.max_violations
        row["worker"] = t.user_attrs.get("worker", "")
        rows.append(row)
    columns = ["number", "state", *(d.key for d in spec.space), "traces",
               *(f"{m}_{s}" for m in REPORTED for s in ("mean", "std", "ci_low", "ci_high", "q")), "feasible", "worker"]
    return pd.DataFrame(rows, columns=columns)


def best_row(frame: pd.DataFrame) -> dict | None:
    """The cheapest finished trial within the budget (lowest number among equals), or None."""
    ok = frame[frame.feasible]
    if ok.empty:
        return None
    return ok.sort_values(["avg_cost_mean", "number"]).iloc[0].to_dict()


def best_trial(study, spec: TuneSpec) -> dict | None:
    return best_row(trials_frame(study, spec))


def front_mask(points: np.ndarray) -> np.ndarray:
    """True for each row that no other row beats: <= in every column and < in one (all minimised)."""
    points = np.asarray(points, dtype=float)
    keep = np.ones(len(points), dtype=bool)
    for i, p in enumerate(points):
        dominated = (points <= p).all(axis=1) & (points < p).any(axis=1)
        keep[i] = not dominated.any()
    return keep


def front_frame(frame: pd.DataFrame, spec: TuneSpec) -> pd.DataFrame:
    """The finished trials on the front of mean cost against violations at the quantile (and latency)."""
    done = frame[frame.state == "COMPLETE"]
    columns = ["avg_cost_mean", "sla_violations_q"] + (["avg_latency_mean"] if spec.with_latency else [])
    if done.empty:
        return done
    return done[front_mask(done[columns].to_numpy(dtype=float))].sort_values(columns).reset_index(drop=True)


def settings_of(row: dict, spec: TuneSpec) -> dict[str, float]:
    return {d.key: (int(row[d.key]) if d.integer else float(row[d.key])) for d in spec.space}


def tuned_scenario(scenario: Scenario, spec: TuneSpec, row: dict) -> Scenario:
    """The scenario with the trial's settings, comparing the tuned policy."""
    tuned = apply_settings(scenario, settings_of(row, spec))
    return tuned.updated(policies={**tuned.policies.model_dump(), "compare": [spec.policy]})


def report(scenario: Scenario, spec: TuneSpec, traces: TraceSet, frame: pd.DataFrame, study_name: str) -> str:
    """A short Markdown report: what was searched, over which traces, and the best settings."""
    done = frame[frame.state == "COMPLETE"]
    best = best_row(frame)
    lines = [f"# Tuning {POLICIES[spec.policy].label} on {scenario.name}", "",
             f"- study: {study_name}; {len(done)} finished trials ({len(frame) - len(done)} failed or cut off); seed {spec.seed}",
             f"- traces: {traces.describe()}",
             f"- space: {', '.join(d.to_text() for d in spec.space)}"]
    if spec.objective == "constrained":
        lines.append(f"- objective: least mean cost with SLA violations <= {spec.max_violations:g} on "
                     f"{spec.quantile:.0%} of traces (TPE, the budget as an Optuna constraint)")
    else:
        lines.append(f"- objective: front of mean cost against violations at the {spec.quantile:.0%} quantile"
                     + (" and mean latency" if spec.with_latency else "") + " (NSGA-II)")
    lines.append("")
    if best is None:
        lines.append(f"No trial met the budget of {spec.max_violations:g} violations at the {spec.quantile:.0%} quantile.")
    else:
        lines += ["## Best settings", "", *(f"- {k} = {v:g}" for k, v in settings_of(best, spec).items()), "",
                  "| metric | mean | std | 95% CI of the mean | quantile |", "|---|---|---|---|---|"]
        for m in REPORTED:
            lines.append(f"| {m} | {best[f'{m}_mean']:.4g} | {best[f'{m}_std']:.3g} | "
                         f"{best[f'{m}_ci_low']:.4g} .. {best[f'{m}_ci_high']:.4g} | {best[f'{m}_q']:.4g} |")
        lines.append(f"\n(trial {int(best['number'])}, over {int(best['traces'])} traces; quantile {spec.quantile:g})")
    return "\n".join(lines) + "\n"


def outputs(scenario: Scenario, spec: TuneSpec, traces: TraceSet, study, study_name: str) -> dict[str, str]:
    """file name -> text of everything a finished study writes: trials.csv, front.csv, best.json,
    report.md and, when a trial met the budget, the deployables for its settings (deploy.deployables)."""
    from .deploy import deployables

    frame = trials_frame(study, spec)
    best = best_row(frame)
    text = report(scenario, spec, traces, frame, study_name)
    files = {"trials.csv": frame.to_csv(index=False), "front.csv": front_frame(frame, spec).to_csv(index=False)}
    summary = {"study": study_name, "policy": spec.policy, "spec": json.loads(spec.fingerprint()),
               "traces": traces.describe(), "best": None}
    if best is not None:
        tuned = tuned_scenario(scenario, spec, best)
        made = deployables(tuned, spec.policy)
        notes = [n for _, ns in made.values() for n in ns]
        if notes:
            text += "\n## Notes on the deployable outputs\n\n" + "".join(f"- {n}\n" for n in notes)
        files.update({name: body for name, (body, _) in made.items()})
        clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in best.items()}
        summary["best"] = {"trial": int(best["number"]), "settings": settings_of(best, spec),
                           "statistics": {k: clean[k] for k in clean if k.startswith(REPORTED)}}
    files["best.json"] = json.dumps(summary, indent=2, default=float) + "\n"
    files["report.md"] = text
    return files
