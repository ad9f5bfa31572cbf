"""The sidebar: one scenario shared by every page, edited through grouped controls.

Widgets take their starting values from `base` (the scenario last loaded, reset
or picked as a preset) and never from the scenario they produce, so an edit is
never fought by its own result. Loading a new base bumps a generation number
that is part of every widget key, which gives every control a fresh start.

An edit that breaks a rule shows its message in the section it belongs to and
the pages keep drawing the last valid scenario.

Every field of the scenario has a control, so a loaded scenario that nobody edits
comes back unchanged. Settings that only matter to a policy (the lookahead depth,
the autoscalers' knobs) show only while that policy is compared; while hidden they
keep their last value (`s.kept`), else the base's.

The page URL carries the current scenario (scaling_plane.share): a session opened
from a link starts from the link's scenario, and every run writes the scenario
back, so a reload, a bookmark or a page change keeps the view.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass
from dataclasses import field as dataclass_field
from typing import Any

import pandas as pd
import streamlit as st
from pydantic import ValidationError

from ..data import price_sheets
from ..model import share
from ..model.baseline_settings import HPA, VPA, Spanner
from ..model.scenario import (
    LATENCY_MODELS,
    POLICY_KEYS,
    SLA,
    Coefficients,
    Control,
    PolicySettings,
    Scenario,
    ScenarioError,
    Source,
    Tier,
    Weights,
    Workload,
    carry_provenance,
    error_messages,
    load_preset,
    location,
    parse_scenario,
    preset_names,
)
from ..model.traces import GENERATOR_LABELS, GENERATORS, MAX_STEPS, TraceError, generate
from ..policies.catalog import POLICIES
from . import cache
from .frame import escape_markdown

TIER_COLUMNS = ["name", "cpu", "ram_gb", "bandwidth_gbps", "iops", "cost"]
SECTIONS = {
    "tiers": "Tier specs",
    "node_counts": "Node counts",
    "coefficients": "Surface coefficients",
    "weights": "Objective weights",
    "sla": "SLA limits",
    "latency_model": "Latency model",
    "workload": "Workload",
    "control": "Control",
    "policies": "Policies",
}
LATENCY_LABELS = {"static": "static (paper)", "queueing": "queueing: M/M/1", "mmc": "M/M/c"}
LATENCY_CAPTIONS = {
    "static": "Latency comes from the surfaces alone: load never slows a node down (the paper's model).",
    "queueing": "Latency grows as L / (1 - u) with utilization u, an M/M/1 queue; at u >= 1 it saturates.",
    "mmc": "An M/M/c queue with one server per node: more nodes absorb the same load with less queueing.",
}
LOOKAHEAD_KEYS = {"lookahead", "lookahead_oracle"}
# The autoscaler baselines with settings: (field of PolicySettings, its model, sub-heading, policy keys using it).
BASELINE_SETTINGS = (
    ("hpa", HPA, "Kubernetes HPA", {"hpa"}),
    ("vpa", VPA, "VPA-like", {"vpa"}),
    ("spanner", Spanner, "Spanner autoscaler", {"spanner_stepwise", "spanner_linear"}),
)
TIMED_KEYS = set().union(*(keys for *_, keys in BASELINE_SETTINGS))  # they turn minutes into steps


def _help(model, field: str) -> str:
    return model.model_fields[field].description or ""


def _state():
    s = st.session_state
    if "base" not in s:
        s.preset, s.base, s.share_error = _opened_link(st.query_params.to_dict())
        s.scenario = s.base
        s.gen = 0
    if "kept" not in s:
        s.kept = {}
    return s


def _opened_link(params: dict) -> tuple[str, Scenario, str | None]:
    """The preset and scenario a session starts from (the page link's, else the first preset's),
    and why the link could not be opened."""
    first = preset_names()[0]
    if not share.ours(params):
        return first, load_preset(first), None
    try:
        return params.get(share.PRESET, first), share.from_query(params), None
    except share.ShareError as exc:
        return first, load_preset(first), (f"This link's scenario could not be opened: {exc}. "
                                           f"Showing the {first} preset instead.")


def _write_link(s) -> int | None:
    """Put the scenario into the page URL (only when it changed, so no extra reruns).

    Returns the link's length when it is too long for a URL, which then names only the preset.
    """
    key = (s.preset, s.scenario)
    if s.get("share_link") is None or s.share_link[0] != key:  # a long trace takes a while: once per scenario
        query = share.to_query(s.scenario, s.preset)
        fits = share.link_fits(query)
        s.share_link = (key, query if fits else {share.PRESET: s.preset}, None if fits else share.query_length(query))
    _, query, too_long = s.share_link
    current = st.query_params.to_dict()
    wanted = {**{name: v for name, v in current.items() if not share.is_ours(name)}, **query}
    if wanted != current:
        st.query_params.from_dict(wanted)
    return too_long


def adopt(scenario: Scenario) -> None:
    """Make `scenario` the new base: every control starts again from it."""
    s = st.session_state
    s.base = s.scenario = scenario
    s.gen += 1
    s.kept = {}  # values of hidden controls belong to the old base


def _on_preset() -> None:
    s = st.session_state
    s.preset = s["preset_choice"]
    adopt(load_preset(s.preset))


PAPER_TIERS = "paper"
TIER_SOURCES = [PAPER_TIERS, *price_sheets.families()]


def _tier_source_label(key: str) -> str:
    if key == PAPER_TIERS:
        return "The paper's synthetic tiers"
    sheet = price_sheets.family(key)
    return f"{sheet.provider} {sheet.family} ({sheet.region})"


def _on_tiers() -> None:
    s = st.session_state
    key = s[f"tier_source@{s.gen}"]
    if key == PAPER_TIERS:
        tiers, source = load_preset("paper").tiers, Source(kind="preset", name="paper")
    else:
        tiers, source = price_sheets.tiers(key), Source(**price_sheets.source(key))
    adopt(s.scenario.with_tiers(tiers, source))


def _on_reset() -> None:
    adopt(load_preset(st.session_state.preset))


def phases(intensities) -> pd.DataFrame:
    """Run-length form of a trace: one row per constant stretch."""
    rows: list[dict] = []
    for v in intensities:
        if rows and rows[-1]["intensity"] == v:
            rows[-1]["steps"] += 1
        else:
            rows.append({"intensity": float(v), "steps": 1})
    return pd.DataFrame(rows, columns=["intensity", "steps"])


def trace_from_phases(table: pd.DataFrame) -> tuple[list[float] | None, str | None]:
    """The trace a phase table describes, or an error naming the row."""
    trace: list[float] = []
    for n, row in enumerate(table.itertuples(index=False), start=1):
        level, steps = row.intensity, row.steps
        if level is None or steps is None or pd.isna(level) or pd.isna(steps):
            return None, f"phase row {n}: fill in both the intensity and the number of steps"
        if not math.isfinite(level) or level < 0:
            return None, f"phase row {n}: intensity must be a finite number >= 0 (got {level:g})"
        if steps < 0 or steps != int(steps):
            return None, f"phase row {n}: steps must be a whole number >= 0 (got {steps:g})"
        trace += [float(level)] * int(steps)
    if not trace:
        return None, "the trace is empty: add a phase with at least one step"
    return trace, None


def parse_node_counts(text: str) -> tuple[list[int] | None, str | None]:
    parts = [p.strip() for p in text.replace(";", ",").split(",") if p.strip()]
    try:
        values = [int(p) for p in parts]
    except ValueError:
        return None, f"node counts must be whole numbers separated by commas (got {text!r})"
    return values, None


def _tiers_from_table(table: pd.DataFrame) -> list[dict]:
    rows = []
    for rec in table.to_dict("records"):
        row = {}
        for col in TIER_COLUMNS:
            v = rec.get(col)
            row[col] = None if v is None or (isinstance(v, float) and math.isnan(v)) else v
        if isinstance(row["name"], str):
            row["name"] = row["name"].strip()
        rows.append(row)
    return rows


def _section_errors(error: ValidationError) -> dict[str, list[str]]:
    """Group the problems by the sidebar section that holds the field."""
    grouped: dict[str, list[str]] = defaultdict(list)
    for loc, text in error_messages(error):
        section = str(loc[0]) if loc and str(loc[0]) in SECTIONS else "control"  # cross-field rules: start config
        if section == "tiers" and len(loc) >= 2 and isinstance(loc[1], int):
            text = text.replace(location(loc[:2]), f"tier row {loc[1] + 1}", 1)
        grouped[section].append(text)
    return dict(grouped)


class Invalid(Exception):
    """A section's controls hold something that cannot be a scenario: the message goes beside them."""


@dataclass
class _Form:
    """What every section reads: the scenario it starts from, the widget keys of this edit generation,
    and the parts drawn so far (the control section offers the node counts and tiers typed above it)."""

    s: Any
    base: Scenario
    parts: dict = dataclass_field(default_factory=dict)
    trace_source: Source | None = None

    def k(self, name: str) -> str:
        return f"{name}@{self.s.gen}"


def scenario_sidebar() -> Scenario:
    """Draw the scenario controls; return the scenario every page should use."""
    s = _state()
    form = _Form(s, s.base)
    banner = _preset_controls(s)
    errors: dict[str, list[str]] = {}
    slots = {}
    for section, draw in SECTION_CONTROLS.items():
        with st.sidebar.expander(SECTIONS[section], expanded=section == "sla"):
            try:
                form.parts[section] = draw(form)
            except Invalid as exc:
                form.parts[section] = None
                errors[section] = [str(exc)]
            slots[section] = st.empty()

    if not errors:
        try:
            story = {"description": form.base.description, "look_at": form.base.look_at}  # no control: kept
            candidate = Scenario.model_validate({"name": form.base.name, **story, **form.parts})
        except ValidationError as exc:
            errors = _section_errors(exc)
        else:
            candidate = carry_provenance(form.base, candidate)
            if form.trace_source is not None and candidate.provenance.trace != form.trace_source:
                candidate = candidate.updated(provenance={**candidate.provenance.model_dump(),
                                                          "trace": form.trace_source.model_dump()})
            s.scenario = candidate

    for section, messages in errors.items():
        slots[section].error("\n\n".join(map(escape_markdown, messages)), icon=":material/error:")
    if errors:
        where = ", ".join(SECTIONS[sec] for sec in errors)
        banner.warning(f"Fix the highlighted field in {where}. The pages show the last valid scenario.",
                       icon=":material/warning:")

    _files(s, _write_link(s))
    return s.scenario


def _preset_controls(s):
    """The header, a bad link's reason, the preset picker and Reset; returns the slot for the banner."""
    sb = st.sidebar
    sb.header("Scenario")
    if s.get("share_error"):
        sb.error(escape_markdown(s.pop("share_error")), icon=":material/link_off:")
    names = preset_names()
    if s.get("preset_choice", s.preset) != s.preset:  # the preset was set from elsewhere (the tour)
        s["preset_choice"] = s.preset
    sb.selectbox("Preset", names, index=names.index(s.preset), key="preset_choice", on_change=_on_preset,
                 help="A bundled scenario to start from; the paper's setup comes first.")
    sb.button("Reset to preset", on_click=_on_reset, width="stretch",
              help="Throw away every edit and restore the chosen preset.")
    return sb.empty()


def _tier_controls(form: _Form) -> list[dict]:
    base = form.base
    st.selectbox("Load tiers from", TIER_SOURCES, index=None, placeholder="a price sheet, or the paper's tiers",
                 format_func=_tier_source_label, key=form.k("tier_source"), on_change=_on_tiers,
                 help="Replace the tiers with a cloud instance family's published sizes and on-demand prices "
                      "(docs/price-sheets.md), or with the paper preset's synthetic tiers.")
    if base.provenance.tiers is not None and base.provenance.tiers.kind == "price_sheet":
        st.caption(f"{escape_markdown(base.provenance.tiers.detail)}. The surface coefficients were fitted to "
                   "synthetic tiers: re-fit them from measurements before reading much into these results.")
    st.caption("One row per vertical tier, smallest first. Add or delete rows to change the plane.")
    table = st.data_editor(
        pd.DataFrame([t.model_dump() for t in base.tiers], columns=TIER_COLUMNS),
        key=form.k("tiers"), num_rows="dynamic", hide_index=True, width="stretch",
        column_config={
            "name": st.column_config.TextColumn("name", help=_help(Tier, "name"), required=True),
            "cpu": st.column_config.NumberColumn("cpu", help=_help(Tier, "cpu")),
            "ram_gb": st.column_config.NumberColumn("ram GB", help=_help(Tier, "ram_gb")),
            "bandwidth_gbps": st.column_config.NumberColumn("net Gbps", help=_help(Tier, "bandwidth_gbps")),
            "iops": st.column_config.NumberColumn("IOPS", help=_help(Tier, "iops"), format="%d"),
            "cost": st.column_config.NumberColumn("$/h", help=_help(Tier, "cost"), format="%.3f"),
        },
    )
    return _tiers_from_table(table)


def _node_count_controls(form: _Form) -> list[int]:
    text = st.text_input("Node counts H", ", ".join(str(n) for n in form.base.node_counts), key=form.k("nodes"),
                         help=Scenario.model_fields["node_counts"].description + " Separate them with commas.")
    node_counts, err = parse_node_counts(text)
    if err:
        raise Invalid(err)
    return node_counts


def _coefficient_controls(form: _Form) -> dict:
    cols = st.columns(2)
    coeffs = {}
    for n, name in enumerate(Coefficients.model_fields):
        value = float(getattr(form.base.coefficients, name))
        coeffs[name] = cols[n % 2].number_input(
            name, min_value=0.0, value=value, step=_step(value), format="%g", key=form.k(f"co_{name}"),
            help=_help(Coefficients, name),
        )
    return coeffs


def _weight_controls(form: _Form) -> dict:
    weights = {}
    for name in Weights.model_fields:
        value = float(getattr(form.base.weights, name))
        top = max(4 * value, 1.0) if name != "delta" else max(4 * value, 0.01)
        weights[name] = st.slider(name, 0.0, top, value, step=top / 200, format="%g", key=form.k(f"w_{name}"),
                                  help=_help(Weights, name))
    return weights


def _sla_controls(form: _Form) -> dict:
    sla = form.base.sla
    return {
        "max_latency": st.slider("Max latency", 0.1, max(50.0, 3 * sla.max_latency), float(sla.max_latency),
                                 step=0.1, key=form.k("sla_lat"), help=_help(SLA, "max_latency")),
        "throughput_buffer": st.slider("Throughput buffer", 0.5, 3.0, float(sla.throughput_buffer), step=0.05,
                                       key=form.k("sla_buf"), help=_help(SLA, "throughput_buffer")),
    }


def _latency_model_controls(form: _Form) -> str:
    latency_model = st.radio(
        "How latency responds to load", LATENCY_MODELS, index=LATENCY_MODELS.index(form.base.latency_model),
        format_func=LATENCY_LABELS.get, key=form.k("latency_model"), help=_help(Scenario, "latency_model"))
    st.caption(LATENCY_CAPTIONS[latency_model])
    return latency_model


def _workload_controls(form: _Form) -> dict:
    wl = form.base.workload
    read_ratio = st.slider("Read ratio", 0.0, 1.0, float(wl.read_ratio), step=0.01, key=form.k("read"),
                           help=_help(Workload, "read_ratio"))
    tpi = st.number_input("Throughput per intensity", min_value=0.0, value=float(wl.throughput_per_intensity),
                          step=10.0, format="%g", key=form.k("tpi"), help=_help(Workload, "throughput_per_intensity"))
    trace, form.trace_source, err = _trace_controls(form.base, form.k)
    if err:
        raise Invalid(err)
    st.caption(f"{len(trace):,} steps, mean intensity {sum(trace) / len(trace):.4g}, peak {max(trace):.4g}")
    return {"intensities": trace, "read_ratio": read_ratio, "throughput_per_intensity": tpi}


def _control_controls(form: _Form) -> dict:
    ctrl, k = form.base.control, form.k
    node_options = form.parts.get("node_counts") or list(form.base.node_counts)
    tier_options = [t["name"] for t in form.parts["tiers"] if isinstance(t.get("name"), str)] or list(form.base.tier_names)
    start_nodes = st.selectbox("Start node count", node_options, key=k("start_nodes"),
                               index=node_options.index(ctrl.start_nodes) if ctrl.start_nodes in node_options else 0,
                               help=_help(Control, "start_nodes"))
    start_tier = st.selectbox("Start tier", tier_options, key=k("start_tier"),
                              index=tier_options.index(ctrl.start_tier) if ctrl.start_tier in tier_options else 0,
                              help=_help(Control, "start_tier"))
    node_pen = st.slider("Node move penalty", 0.0, max(10.0, 2 * ctrl.node_move_penalty), float(ctrl.node_move_penalty),
                         step=0.1, key=k("pen_h"), help=_help(Control, "node_move_penalty"))
    tier_pen = st.slider("Tier move penalty", 0.0, max(10.0, 2 * ctrl.tier_move_penalty), float(ctrl.tier_move_penalty),
                         step=0.1, key=k("pen_v"), help=_help(Control, "tier_move_penalty"))
    # a number, not a slider: a useful epsilon is on the scale of the objective, which varies a lot
    hysteresis = st.number_input("Hysteresis", min_value=0.0, value=float(ctrl.hysteresis), step=1.0, format="%g",
                                 key=k("hysteresis"), help=_help(Control, "hysteresis"))
    st.markdown("**Provisioning delays** (steps)")
    c1, c2 = st.columns(2, vertical_alignment="bottom")
    h_delay = c1.number_input("Horizontal", 0, 1000, int(ctrl.horizontal_delay), step=1, key=k("delay_h"),
                              help=_help(Control, "horizontal_delay"))
    v_delay = c2.number_input("Vertical", 0, 1000, int(ctrl.vertical_delay), step=1, key=k("delay_v"),
                              help=_help(Control, "vertical_delay"))
    transition = st.slider("Capacity while changing", min(0.01, ctrl.transition_capacity), 1.0,
                           float(ctrl.transition_capacity), step=0.01, key=k("transition"),
                           help=_help(Control, "transition_capacity"))
    return {"start_nodes": start_nodes, "start_tier": start_tier, "node_move_penalty": node_pen,
            "tier_move_penalty": tier_pen, "hysteresis": hysteresis, "horizontal_delay": h_delay,
            "vertical_delay": v_delay, "transition_capacity": transition}


def _policies_section(form: _Form) -> dict:
    policies, err = _policy_controls(form.base.policies, form.s.scenario.policies, form.s.kept, form.k)
    if err:
        raise Invalid(err)
    return policies


SECTION_CONTROLS = {
    "tiers": _tier_controls,
    "node_counts": _node_count_controls,
    "coefficients": _coefficient_controls,
    "weights": _weight_controls,
    "sla": _sla_controls,
    "latency_model": _latency_model_controls,
    "workload": _workload_controls,
    "control": _control_controls,
    "policies": _policies_section,
}
"""Each sidebar section in order, drawing its controls and returning its part of the scenario."""


TRACE_MODES = ("Phases", "Generator", "CSV file")


def _trace_controls(base: Scenario, k) -> tuple[list[float] | None, Source | None, str | None]:
    """The trace (typed in as phases, generated, or imported), where it came from, or an error."""
    was = base.provenance.trace
    generated = was is not None and was.kind == "generator" and was.generator is not None
    start = 1 if generated and was.generator.kind != "phases" else 2 if was is not None and was.kind == "file" else 0
    mode = st.radio("Trace", TRACE_MODES, index=start, horizontal=True, key=k("trace_mode"),
                    help="Type the trace in as phases, generate one, or import request rates from a CSV file.")
    if mode == "Phases":
        st.caption("Each row holds one intensity for a number of steps.")
        table = st.data_editor(
            phases(base.workload.intensities), key=k("phases"), num_rows="dynamic", hide_index=True, width="stretch",
            column_config={
                "intensity": st.column_config.NumberColumn("intensity", help=_help(Workload, "intensities"), min_value=0.0),
                "steps": st.column_config.NumberColumn("steps", help="How many consecutive steps hold this intensity.",
                                                       min_value=0, step=1, format="%d"),
            },
        )
        trace, err = trace_from_phases(table)
        return trace, None, err
    if mode == "Generator":
        kinds = [kind for kind in GENERATORS if kind != "phases"]  # phases have their own editor
        current = was.generator if generated and was.generator.kind != "phases" else None
        kind = st.selectbox("Generator", kinds, index=kinds.index(current.kind) if current else 0,
                            format_func=GENERATOR_LABELS.get, key=k("generator"))
        model = GENERATORS[kind]
        st.caption(model.__doc__ or "")
        values = current.model_dump() if current is not None and current.kind == kind else model().model_dump()
        names = [n for n in model.model_fields if n != "kind"]
        params = {}
        for pair in (names[n:n + 2] for n in range(0, len(names), 2)):
            for col, name in zip(st.columns(2, vertical_alignment="bottom"), pair):
                params[name] = _setting_input(col, model, name, values[name], k(f"gen_{kind}_{name}"))
        try:
            spec = model.model_validate({"kind": kind, **params})
            trace = list(generate(spec))
        except ValidationError as exc:
            return None, None, "; ".join(text for _, text in error_messages(exc))
        except TraceError as exc:
            return None, None, str(exc)
        return trace, Source.generated(spec), None
    upload = st.file_uploader("Trace CSV", type=["csv", "txt"], key=k("trace_file"),
                              help="One column of request rates, or a timestamp and one or more counts; "
                                   "empty cells are filled by interpolation.")
    if upload is None:
        kept = was if was is not None and was.kind == "file" else None
        st.caption(f"Keeping the current trace{f' (from {escape_markdown(kept.name)})' if kept else ''}; "
                   "upload a file to replace it.")
        return list(base.workload.intensities), kept, None
    data = upload.getvalue()
    try:
        columns, rows = cache.trace_layout(data, upload.name)
        if not columns:
            cache.read_trace_csv(data, upload.name, None, None, None)  # raises the message naming the problem
        column = st.selectbox("Column", columns, key=k("trace_column"))
        c1, c2 = st.columns(2, vertical_alignment="bottom")
        # One step per row by default, capped at what a trace may hold; keyed by the file, so a new
        # file starts from its own row count.
        steps = c1.number_input("Steps", 1, MAX_STEPS, min(max(rows, 1), MAX_STEPS), step=1,
                                key=k(f"trace_steps_{upload.file_id}"),
                                help=f"Resample to this many steps (bin means when shrinking, interpolation when "
                                     f"stretching). The file's {rows:,} rows give one step each, up to "
                                     f"{MAX_STEPS:,}.")
        scaled = c2.checkbox("Scale", value=True, key=k("trace_scaled"),
                             help="Map the trace's minimum and maximum onto an intensity range.")
        scale = None
        if scaled:
            c3, c4 = st.columns(2)
            low = c3.number_input("Low", 0.0, None, 20.0, step=10.0, format="%g", key=k("trace_low"))
            high = c4.number_input("High", 0.0, None, 200.0, step=10.0, format="%g", key=k("trace_high"))
            scale = (low, high)
        imported = cache.read_trace_csv(data, upload.name, column, None if steps == rows else int(steps), scale)
    except TraceError as exc:
        return None, None, str(exc)
    if rows > MAX_STEPS and steps == MAX_STEPS:
        st.caption(f"The file has {rows:,} rows, more than the {MAX_STEPS:,} steps a trace may hold, so it was "
                   f"resampled to {MAX_STEPS:,} steps (the mean of each run of rows). Set Steps to choose another "
                   "length.")
    st.caption(escape_markdown(imported.describe()))
    return list(imported.intensities), Source.imported(imported), None


def _policy_label(key: str) -> str:
    return POLICIES[key].label


def _policy_controls(pol: PolicySettings, last: PolicySettings, kept: dict, k) -> tuple[dict, str | None]:
    """The policies to compare and the settings of those compared; the others are carried over.

    `pol` is the base's settings (where controls start), `last` the last valid scenario's.
    """
    compare = st.multiselect(
        "Compare", list(POLICY_KEYS), default=list(pol.compare), format_func=_policy_label, key=k("compare"),
        placeholder="Pick policies", wrap=True, help=_help(PolicySettings, "compare") + (
            " The first three are the paper's; the lookahead variants plan a few steps ahead; the offline "
            "optima know the whole trace (the best any policy can do); the rest stand for how clusters are "
            "scaled today (docs/baselines.md)."))
    chosen = set(compare)
    # A control is drawn only while a compared policy uses it. It starts from (and records) its kept
    # value, so hiding it and showing it again loses nothing; a hidden one contributes that value,
    # unless it breaks a rule: nobody could fix it while hidden, so it goes back to the last valid one.
    value = lambda name, current: kept.get(name, current)  # noqa: E731

    if chosen & LOOKAHEAD_KEYS:
        kept["lookahead_depth"] = st.slider(
            "Lookahead depth", 1, 6, int(value("lookahead_depth", pol.lookahead_depth)), key=k("lookahead_depth"),
            help=_help(PolicySettings, "lookahead_depth"))
    if chosen & TIMED_KEYS:
        kept["step_minutes"] = st.number_input(
            "Step length (minutes)", min_value=0.0, value=float(value("step_minutes", pol.step_minutes)), step=1.0,
            format="%g", key=k("step_minutes"), help=_help(PolicySettings, "step_minutes"))
        st.caption("The windows, cooldowns and history below are in minutes.")
    elif not _valid(PolicySettings, {"step_minutes": value("step_minutes", pol.step_minutes)}):
        kept["step_minutes"] = last.step_minutes
    settings = {"compare": compare, "lookahead_depth": value("lookahead_depth", pol.lookahead_depth),
                "step_minutes": value("step_minutes", pol.step_minutes)}

    for field, model, heading, keys in BASELINE_SETTINGS:
        current = getattr(pol, field)
        names = list(model.model_fields)
        if chosen & keys:
            st.markdown(f"**{heading}**")
            for pair in (names[n:n + 2] for n in range(0, len(names), 2)):  # one row of two, inputs aligned
                for col, name in zip(st.columns(2, vertical_alignment="bottom"), pair):
                    kept[f"{field}_{name}"] = _setting_input(
                        col, model, name, value(f"{field}_{name}", getattr(current, name)), k(f"{field}_{name}"))
        settings[field] = {name: value(f"{field}_{name}", getattr(current, name)) for name in names}
        if not chosen & keys and not _valid(model, settings[field]):
            settings[field] = getattr(last, field).model_dump()
            kept.update({f"{field}_{name}": v for name, v in settings[field].items()})

    if compare and not chosen & (LOOKAHEAD_KEYS | TIMED_KEYS):
        st.caption("Compare a lookahead or an autoscaler to set its knobs here.")
    return settings, None if compare else "Pick at least one policy to compare."


def _valid(model, values: dict) -> bool:
    try:
        model.model_validate(values)
    except ValidationError:
        return False
    return True


def _setting_input(col, model, name: str, value, key: str):
    """A number input bounded by the field's constraints (strict bounds are left to validation)."""
    field = model.model_fields[name]
    lo = hi = None
    for rule in field.metadata:
        lo = getattr(rule, "ge", getattr(rule, "gt", lo))
        hi = getattr(rule, "le", getattr(rule, "lt", hi))
    label = name.removesuffix("_minutes").replace("_", " ").capitalize()  # times: the caption names the unit
    if field.annotation is int:
        return col.number_input(label, min_value=lo, max_value=hi, value=int(value), step=1, key=key,
                                help=_help(model, name))
    step = 0.01 if hi is not None and hi <= 1 else (1.0 if value < 1000 else 60.0)
    return col.number_input(label, min_value=None if lo is None else float(lo), max_value=None if hi is None else float(hi),
                            value=float(value), step=step, format="%g", key=key, help=_help(model, name))


def _step(value: float) -> float:
    if value <= 0:
        return 0.1
    return float(10 ** math.floor(math.log10(value)) / 10)


def _files(s, too_long: int | None) -> None:
    sb = st.sidebar
    sb.divider()
    scenario: Scenario = s.scenario
    sb.download_button("Download scenario JSON", scenario.to_json(), file_name=f"{_slug(scenario.name)}.json",
                       mime="application/json", width="stretch", icon=":material/download:", on_click="ignore")
    if too_long:
        sb.caption(f":material/link_off: This scenario is too large for a link ({too_long:,} characters, the limit "
                   f"is {share.MAX_QUERY_CHARS:,}), so the page URL names only its preset. Share the JSON file instead.")
    upload = sb.file_uploader("Load a scenario JSON", type=["json"], key=f"upload@{s.gen}",
                              help="A file written by this tool or by `python -m scaling_plane scenario`.")
    if upload is not None:
        try:
            loaded = parse_scenario(upload.getvalue(), source=upload.name)
        except ScenarioError as exc:
            sb.error(escape_markdown(exc), icon=":material/error:")
        else:
            adopt(loaded)
            st.rerun()


def _slug(name: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_" else "-" for c in name.lower())
    return keep.strip("-") or "scenario"
