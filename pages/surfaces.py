import numpy as np
import streamlit as st

from scaling_plane import figures
from scaling_plane.figures.labels import number
from scaling_plane.ui import cache, charts, frame, state

scenario = frame.current_scenario(__file__)
plane = cache.plane(scenario)
trace = np.asarray(scenario.workload.intensities)

st.title("Surfaces over the plane")
st.markdown(
    "Cost and throughput depend only on the configuration, and so does latency under the paper's static model. "
    "Coordination cost, the objective and feasibility also depend on the workload (latency too, under a queueing "
    "model): pick an intensity to see them at that load. Hover a cell for its full breakdown."
)
st.caption(frame.model_note(scenario))


@st.fragment
def surfaces() -> None:
    top = float(max(trace.max() * 1.5, 1.0))
    intensity = st.slider(
        "Workload intensity", 0.0, top, min(frame.surface_intensity(scenario), top), step=top / 300,
        key=state.SURFACE_INTENSITY, on_change=frame.remember_intensity,
        help=f"Demand is {number(scenario.workload.throughput_per_intensity)} ops per interval per unit of "
        f"intensity. The trace ranges from {number(trace.min())} to {number(trace.max())}.",
    )
    best, feasible = plane.optima(intensity)
    named = lambda flat: frame.escape_markdown(plane.label(flat))  # noqa: E731 (tier names are the user's)
    why = plane.infeasibility_reason(plane.at(intensity)).ravel()  # which SLA limit a cell breaks
    at = f"intensity {number(intensity)}"
    if feasible is None:
        st.warning(f"No configuration is feasible at {at}; the lowest F is {named(best)} ({why[best]}).")
    elif feasible == best:
        st.info(f"At {at} the lowest F, {named(best)}, is also feasible.")
    else:
        st.info(
            f"At {at} the lowest objective is **{named(best)}**, but it breaks the SLA ({why[best]}); "
            f"the best feasible configuration is **{named(feasible)}**. The objective alone is not a policy."
        )
    # Only the open tab is drawn: each chart costs the browser time, hidden or not.
    key, parts, three_d = st.tabs(["Objective and feasibility", "Cost, latency, throughput, coordination", "3D surface"],
                                  key="surface_tab", on_change="rerun")
    for tab, pairs in ((key, [("objective", True), ("feasibility", True)]),
                       (parts, [("cost", False), ("latency", False), ("throughput", False), ("coordination", False)])):
        if tab.open:
            with tab:
                columns = st.columns(2)
                for n, (metric, marks) in enumerate(pairs):
                    with columns[n % 2]:
                        charts.show(figures.heatmap.spec(plane, metric, intensity, mark_optima=marks), f"{metric}_heatmap",
                                    height=420)
    if three_d.open:
        with three_d:
            metric = st.selectbox("Surface", list(figures.METRICS), index=1, key="surface_3d_metric",
                                  format_func=lambda m: figures.METRICS[m][0])
            charts.show(figures.surface_3d.spec(plane, metric, intensity), f"{metric}_surface_3d", height=620)


surfaces()
