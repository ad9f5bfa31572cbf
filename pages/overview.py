import streamlit as st

from scaling_plane import POLICIES, figures, summary_frame
from scaling_plane.ui import cache, charts, formulas, frame, story, tables, work

scenario = frame.current_scenario(__file__)
plane = cache.plane(scenario)
runs = work.policy_runs(scenario)

st.title("The Scaling Plane")
st.markdown(
    "A distributed database can grow by **adding nodes** (horizontal, H) or by **moving every node to a "
    "bigger instance** (vertical, the tier V). Each pair (H, V) is a point on a plane, and every point has a "
    "price, a latency and a capacity. Scaling is then a walk over that plane, and a good autoscaler is one "
    "that walks well: **DiagonalScale** may step along either axis or both at once, while the usual "
    "baselines are held to one axis."
)
story.preset_story(scenario)  # what this preset models and what to look at; every preset's in an expander

st.subheader(f"Headline: scenario *{frame.escape_markdown(frame.scenario_title())}*")
n_steps = len(scenario.workload.intensities)


def violations(run) -> str:
    """How many steps of a run break the SLA, and which limit they break."""
    s = run.summary
    if not s["sla_violations"]:
        return f"none in {frame.plural(n_steps, 'step')}"
    kinds = [f"{s[f'{kind}_violations']:,} {kind}" for kind in ("latency", "throughput") if s[f"{kind}_violations"]]
    return f"{s['sla_violations']:,} of {frame.plural(n_steps, 'step')} ({', '.join(kinds)})"


def regret(run) -> str:
    return f"{run.summary['regret_objective']:+.2f} per step against the offline optimum's objective"


def headline(online: list) -> str:
    """The fewest violations and the best objective, and what the one costs against the other:
    a policy that never breaks the SLA by running the largest cluster has not won outright."""
    safest = min(online, key=lambda r: (r.summary["sla_violations"], r.summary["regret_objective"]))
    best = min(online, key=lambda r: (r.summary["regret_objective"], r.summary["sla_violations"]))
    if safest is best or safest.summary["regret_objective"] == best.summary["regret_objective"]:
        return (f"Of the policies that decide step by step, {safest.label} has the fewest SLA violations, "
                f"{violations(safest)}, and the lowest regret, {regret(safest)}.")
    cost, other = safest.summary["avg_cost"], best.summary["avg_cost"]
    price = (f"but costs {cost / other:.1f}x as much as {best.label} ({frame.number(cost)} against "
             f"{frame.number(other)} per hour on average)" if other > 0 and cost > other
             else f"but its objective is worse ({regret(safest)})")
    return (f"Of the policies that decide step by step, {safest.label} has the fewest SLA violations, "
            f"{violations(safest)}, {price}. {best.label} scores best on the objective, which weighs cost, "
            f"latency and throughput ({regret(best)}), and SLA violations in {violations(best)}.")


online = [r for r in runs.values() if not POLICIES[r.key].offline]  # the optima know the future
if online:
    st.markdown(frame.escape_markdown(headline(online)) + " Edit the scenario in the sidebar and everything here "
                "follows.")
tables.summary_table(summary_frame(runs), "overview_summary")
st.caption(frame.escape_markdown(frame.provenance_note(scenario)))

st.subheader("The policies' paths over the plane")
charts.show(figures.policy_trajectories.spec(plane, runs), "policy_trajectories", height=600)

st.subheader("The model, with the current values")
parts = formulas.formulas(scenario)
half = (len(parts) + 1) // 2
for column, chunk in zip(st.columns(2, gap="large"), (parts[:half], parts[half:])):
    with column:
        for caption, latex in chunk:
            if caption:
                st.caption(caption)
            st.latex(latex)
