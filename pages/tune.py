import streamlit as st

from scaling_plane import POLICIES, figures
from scaling_plane.analysis import tuning
from scaling_plane.figures.tuning import tuning_front
from scaling_plane.model.traces import TraceError
from scaling_plane.ui import cache, charts, frame, state, work

scenario = frame.current_scenario(__file__)
s = st.session_state

st.title("Tune: the cheapest settings within an SLA")
if not tuning.available():
    st.info(tuning.INSTALL_HINT[0].upper() + tuning.INSTALL_HINT[1:] + ".", icon=":material/download:")
    st.stop()
st.markdown(
    "Pick a policy, the settings to search and their ranges. Each trial sets them, runs the policy over the "
    "traces below and scores it by its mean cost and its SLA violations at a quantile over those traces; "
    "Optuna searches for the cheapest trial within the violation budget (or the whole front of cost against "
    "violations). The study runs in the background: follow it here, cancel it, or come back to resume it."
)

DEFAULTS = {"diagonal": ["control.hysteresis", "weights.beta"],
            "hpa": ["policies.hpa.target_utilization", "policies.hpa.tolerance", "policies.hpa.scale_down_window_minutes"],
            "spanner_stepwise": ["policies.spanner.high_utilization", "policies.spanner.step_size",
                                 "policies.spanner.scale_in_cooldown_minutes"],
            "spanner_linear": ["policies.spanner.high_utilization", "policies.spanner.scale_in_cooldown_minutes"],
            "vpa": ["policies.vpa.percentile", "policies.vpa.safety_margin"]}


def dimension(key: str, column) -> tuning.Dimension | None:
    """One setting's range controls; None (and the rule beside it) when they make no valid range."""
    now = tuning.current_value(scenario, key)
    low, high = tuning.default_range(scenario, key)
    c1, c2, c3, c4 = column.columns([3, 1, 1, 1], vertical_alignment="bottom")
    c1.markdown(f"**{key}** (now {now:.4g})", help=tuning.SETTINGS[key].help)
    low = c2.number_input("from", value=float(low), key=f"tune_low@{key}", format="%.4g")
    high = c3.number_input("to", value=float(high), key=f"tune_high@{key}", format="%.4g")
    log = c4.checkbox("log scale", key=f"tune_log@{key}")
    try:
        d = tuning.check_dimension(tuning.Dimension(key, low, high, log))
        tuning.check_spec(scenario, tuning.TuneSpec("diagonal", (d,)))
        return d
    except tuning.TuneError as exc:
        column.error(frame.escape_markdown(exc))
        return None


c1, c2 = st.columns([1, 2])
tunable = [k for k in POLICIES if k not in ("optimum", "optimum_local", "lookahead_oracle", "peak")]
policy = c1.selectbox("Policy", tunable, format_func=lambda k: POLICIES[k].label, key="tune_policy")
keys = c2.multiselect("Settings to search", list(tuning.SETTINGS), default=DEFAULTS.get(policy, DEFAULTS["diagonal"]),
                      key=f"tune_keys@{policy}", help="The scenario's numbers (as in What if) and the baselines' settings.")
space = [dimension(k, st) for k in keys]

c1, c2, c3, c4 = st.columns(4)
objective = c1.radio("Objective", ["constrained", "front"], key="tune_objective",
                     format_func={"constrained": "Least cost within the budget", "front": "Front: cost against violations"}.get)
budget = c2.number_input("Violations allowed (steps)", 0.0, value=0.0, step=1.0, key="tune_budget")
quantile = c3.slider("on this share of traces", 0.5, 1.0, 0.9, 0.05, key="tune_quantile",
                     help="The violations are judged at this quantile over the traces: 0.9 = at most the budget on 90%.")
with_latency = c4.checkbox("Latency as a third objective", key="tune_latency", disabled=objective != "front")

c1, c2, c3, c4 = st.columns(4)
kind = c1.radio("Traces", ["one", "bootstrap", "generator", "files"], key="tune_traces",
                format_func={"one": "The scenario's trace", "bootstrap": "Block bootstrap of it",
                             "generator": "Generator variants", "files": "Trace files"}.get)
count = c2.number_input("How many", 1, tuning.MAX_TRACES, 20, key="tune_count", disabled=kind in ("one", "files"))
trials = c3.number_input("Trials", 1, 5000, 50, key="tune_trials")
seed = c4.number_input("Seed", 0, 2**31 - 1, 0, key="tune_seed")
uploads = st.file_uploader("Trace files (CSV)", type="csv", accept_multiple_files=True, key="tune_files") \
    if kind == "files" else []

problem, traces, spec = None, None, None
try:
    if kind == "files":
        if not uploads:
            raise tuning.TuneError("upload one or more trace files")
        traces = tuning.TraceSet("file", tuple(cache.read_trace_csv(f.getvalue(), f.name, None, None, None).intensities
                                                    for f in uploads), ", ".join(f.name for f in uploads))
    else:
        traces = tuning.parse_traces("one" if kind == "one" else f"{kind}:{count}", scenario)
    if None in space:
        raise tuning.TuneError("fix the ranges above")
    spec = tuning.TuneSpec(policy, tuple(space), objective, budget, quantile, with_latency, trials, seed)
except (tuning.TuneError, tuning.TraceSetError, TraceError) as exc:
    problem, spec = str(exc), None
if problem:
    st.error(frame.escape_markdown(problem))

stored = tuning.stored_studies()
c1, c2 = st.columns([2, 3], vertical_alignment="bottom")
name = c1.text_input("Study name", value=f"tune-{policy}", key=f"tune_name@{policy}", max_chars=64,
                     help="An existing study of that name is resumed (same settings and traces) up to the trials asked.")
c2.caption(("Stored studies: " + ", ".join(stored)) if stored else "No stored studies yet.")
name_ok = bool(tuning.NAME.match(name))
if not name_ok:
    c1.error("A study name is 1 to 64 letters, digits, '-' or '_'.")

job: tuning.TuneJob | None = s.get(state.TUNE_JOB)
running = job is not None and job.progress().state == "running"
b1, b2, _ = st.columns([1.4, 1, 3])
label = "Resume study" if name in stored else "Start study"
if b1.button(label, type="primary", icon=":material/play_arrow:", disabled=spec is None or not name_ok or running,
             width="stretch", key="tune_start") and not running:
    try:
        s[state.TUNE_JOB] = tuning.start_tune(scenario, spec, traces, name)
        st.rerun()  # draw the page again with the study running (Start off, Cancel on)
    except tuning.TuneError as exc:
        st.error(frame.escape_markdown(exc))
if b2.button("Cancel", icon=":material/stop:", disabled=not running, width="stretch", key="tune_cancel"):
    job.cancel()
    job.wait(30)  # the trial in hand finishes first (a batch's evaluation is not interrupted)
    st.rerun()


@st.fragment(run_every=1.0)
def follow() -> None:
    job = s.get(state.TUNE_JOB)
    if job is None:
        return
    p = job.progress()
    best = (f"best so far: mean cost {p.best['avg_cost_mean']:.4g}, violations {p.best['sla_violations_q']:g}"
            if p.best else "no trial within the budget yet")
    if p.state == "running":
        st.progress(min(1.0, p.finished / max(1, p.wanted)), text=f"{p.finished} of {p.wanted} trials; {best}")
    elif p.state == "failed":
        st.error(frame.escape_markdown(f"The study stopped: {p.error}"))
    else:
        st.success(f"Study {job.name} {'cancelled' if p.state == 'cancelled' else 'finished'}: {p.finished} "
                   f"finished trials; {best}.")
        if s.get(state.TUNE_SHOWN) != (id(job), p.finished):
            s[state.TUNE_SHOWN] = (id(job), p.finished)
            st.rerun()  # the whole page, to draw the results


follow()

def results(job: tuning.TuneJob) -> None:
    """The finished (or cancelled) study: its front, report, best run and files."""
    st.subheader("The study")
    outputs = job.outputs()
    trials_frame = tuning.trials_frame(job.study, job.spec)
    best = tuning.best_row(trials_frame)
    front = tuning.front_frame(trials_frame, job.spec)
    figure = tuning_front(trials_frame, front, best, job.spec.policy, POLICIES[job.spec.policy].label,
                          job.spec.max_violations if job.spec.objective == "constrained" else None, job.spec.quantile)
    charts.show(figure, "tuning_front", height=480)
    st.markdown(outputs["report.md"].split("\n", 2)[2].replace("\n## ", "\n#### "))  # below the page's subheaders

    best_run = st.container()  # filled last: a large tuned scenario waits there for Run, the files below do not

    st.subheader("Download")
    mimes = {".csv": "text/csv", ".json": "application/json", ".md": "text/markdown", ".yaml": "application/yaml"}
    columns = st.columns(len(outputs))
    for column, (file, text) in zip(columns, outputs.items()):
        column.download_button(file, text, file_name=file, mime=mimes[file[file.rindex("."):]], key=f"dl-tune-{file}",
                               icon=":material/download:", on_click="ignore")

    if best is not None:
        with best_run:
            st.subheader("The best trial's run on the scenario's trace")
            tuned = tuning.tuned_scenario(job.scenario, job.spec, best)
            runs = work.policy_runs(tuned, key="tuned_run")  # cached, and within the budget or on Run
            plane = cache.plane(tuned)
            charts.show(figures.policy_trajectories(plane, runs), "tuned_trajectory", height=480)
            charts.show(figures.latency_over_time(runs, tuned.sla.max_latency), "tuned_latency", height=380)


# The results once the study no longer runs (the fragment above reruns the page when it ends).
if job is not None and job.progress().state != "running":
    results(job)
