import streamlit as st

from scaling_plane import figures, summary_frame
from scaling_plane.analysis import ab
from scaling_plane.figures.labels import plural
from scaling_plane.ui import charts, frame, state, tables, work

scenario = frame.current_scenario(__file__)


def pin() -> None:
    st.session_state[state.PINNED] = st.session_state[state.SCENARIO]  # a frozen Scenario: nothing can change it behind A's back
    st.session_state[state.PINNED_TITLE] = frame.scenario_title()  # "paper (edited)" when it was an edit of the preset


def unpin() -> None:
    st.session_state.pop(state.PINNED, None)
    st.session_state.pop(state.PINNED_TITLE, None)


st.title("A/B: the scenario against a pinned one")
pinned = st.session_state.get(state.PINNED)
if pinned is None:
    st.markdown(
        "Pin the current scenario as **A**, then change anything in the sidebar: the sidebar's scenario becomes "
        "**B**, and this page sets B against A, the summary with the change in every metric and each time series "
        "with A's lines drawn faintly behind B's."
    )
    st.button("Pin the current scenario as A", type="primary", on_click=pin)
    st.stop()

st.markdown(f"**A** is the scenario pinned from *{frame.escape_markdown(st.session_state.get(state.PINNED_TITLE, pinned.name))}*; "
            f"**B** is the sidebar's *{frame.escape_markdown(frame.scenario_title())}*. "
            f"From A to B: {frame.escape_markdown(ab.describe_changes(pinned, scenario))}.")
c1, c2, _ = st.columns([1, 1, 4])
c1.button("Pin again", on_click=pin, help="Replace A with the current scenario", width="stretch")
c2.button("Unpin", on_click=unpin, help="Forget A", width="stretch")
if pinned == scenario:
    st.info("B is still A: change anything in the sidebar to compare.")

runs_a, runs_b = work.policy_runs(pinned, "pinned"), work.policy_runs(scenario)
deltas = ab.summary_deltas(summary_frame(runs_a), summary_frame(runs_b))

st.subheader("Summary")
many = len(deltas) > 3  # three policies' A, B and Δ fit beside each other at 1280 px; more do not
if many and not st.toggle("Every metric, with A, B and Δ side by side", key="ab_every_metric",
                          help="The table then scrolls sideways."):
    tables.ab_compact_table(deltas)
    st.caption("Each cell is A → B, with the change B - A when there is one; lower is better for all four. Each side's regret is "
               "against its own offline optimum.")
else:
    tables.delta_table(deltas, ab.MAIN_KEYS)
    st.caption("Δ is B minus A; green where B is better (lower), red where it is worse. Each side's regret is "
               "against its own offline optimum. A '-' marks a policy compared on one side only.")
st.download_button("Summary deltas CSV", deltas.to_csv(index=False), "ab_summary.csv", "text/csv",
                   help="Every summary metric: A, B and B - A, one row per policy", on_click="ignore")

st.subheader("Over time")
longest = max(len(pinned.workload.intensities), len(scenario.workload.intensities))
v1, v2, _ = st.columns([2, 1, 2], vertical_alignment="bottom")
view = v1.segmented_control(
    "Draw", ["Every step", "Rolling mean"], default="Rolling mean" if longest > 500 else "Every step",
    key="ab_view", help="On a long trace every step's line is a tangle: a rolling mean shows the trend of each.")
smooth = view == "Rolling mean"
window = v2.number_input("Window (steps)", 1, max(1, longest), ab.default_window(longest), key="ab_window",
                         disabled=not smooth, help="How many steps each point of the rolling mean averages.")
shown_a, shown_b = (ab.rolling(runs_a, window), ab.rolling(runs_b, window)) if smooth else (runs_a, runs_b)
over_time = {
    "Latency": lambda style="web": figures.latency_over_time.spec(
        shown_b, scenario.sla.max_latency, shown_a, pinned.sla.max_latency, style=style),
    "Throughput against demand": lambda style="web": figures.throughput_over_time.spec(
        shown_b, scenario.sla.throughput_buffer, shown_a, pinned.sla.throughput_buffer, style=style),
    "Cost": lambda style="web": figures.cost_over_time.spec(shown_b, shown_a, style=style),
    "Objective": lambda style="web": figures.objective_over_time.spec(shown_b, shown_a, style=style),
}
stems = ["ab_latency_over_time", "ab_throughput_over_time", "ab_cost_over_time", "ab_objective_over_time"]
if smooth:
    stems = [f"{stem}_rolling_{window}" for stem in stems]
for tab, build, stem in zip(st.tabs(list(over_time), key="ab_over_time_tab", on_change="rerun"), over_time.values(),
                            stems):
    if tab.open:
        with tab:
            charts.show(build(), stem.removesuffix(f"_rolling_{window}"), height=500)
if smooth:
    st.caption(f"Each line is the mean of {plural(window, 'step')} around each step; an x still marks a step "
               "that breaks the SLA, drawn on the mean, and a window that holds a saturated step is drawn at the top.")
st.caption("Download any of the four overlaid figures, as drawn (each is made when its button is pressed):")
charts.figure_downloads(dict(zip(stems, over_time.values())), "ab")
