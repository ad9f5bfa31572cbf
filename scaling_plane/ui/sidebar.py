"""The sidebar: one scenario shared by every page, edited through grouped controls.

Widgets take their starting values from `base` (the scenario last loaded, reset
or picked as a preset) and never from the scenario they produce, so an edit is
never fought by its own result. Loading a new base bumps a generation number
that is part of every widget key, which gives every control a fresh start.

An edit that breaks a rule shows its message in the section it belongs to and
the pages keep drawing the last valid scenario.
"""

from __future__ import annotations

import math
from collections import defaultdict

import pandas as pd
import streamlit as st
from pydantic import ValidationError

from ..scenario import (
    SLA,
    Coefficients,
    Control,
    Scenario,
    ScenarioError,
    Tier,
    Weights,
    Workload,
    error_messages,
    load_preset,
    location,
    parse_scenario,
    preset_names,
)

TIER_COLUMNS = ["name", "cpu", "ram_gb", "bandwidth_gbps", "iops", "cost"]
SECTIONS = {
    "tiers": "Tier specs",
    "node_counts": "Node counts",
    "coefficients": "Surface coefficients",
    "weights": "Objective weights",
    "sla": "SLA limits",
    "workload": "Workload",
    "control": "Control",
}


def _help(model, field: str) -> str:
    return model.model_fields[field].description or ""


def _state():
    s = st.session_state
    if "base" not in s:
        s.preset = preset_names()[0]
        s.base = load_preset(s.preset)
        s.scenario = s.base
        s.gen = 0
    return s


def _adopt(scenario: Scenario) -> None:
    s = st.session_state
    s.base = s.scenario = scenario
    s.gen += 1


def _on_preset() -> None:
    s = st.session_state
    s.preset = s["preset_choice"]
    _adopt(load_preset(s.preset))


def _on_reset() -> None:
    _adopt(load_preset(st.session_state.preset))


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


def scenario_sidebar() -> Scenario:
    """Draw the scenario controls; return the scenario every page should use."""
    s = _state()
    base: Scenario = s.base
    k = lambda name: f"{name}@{s.gen}"  # noqa: E731
    errors: dict[str, list[str]] = {}
    slots = {}
    sb = st.sidebar
    sb.header("Scenario")
    names = preset_names()
    sb.selectbox("Preset", names, index=names.index(s.preset), key="preset_choice", on_change=_on_preset,
                 help="A bundled scenario to start from; the paper's setup comes first.")
    sb.button("Reset to preset", on_click=_on_reset, width="stretch",
              help="Throw away every edit and restore the chosen preset.")
    banner = sb.empty()

    with sb.expander(SECTIONS["tiers"], expanded=False):
        st.caption("One row per vertical tier, smallest first. Add or delete rows to change the plane.")
        table = st.data_editor(
            pd.DataFrame([t.model_dump() for t in base.tiers], columns=TIER_COLUMNS),
            key=k("tiers"), num_rows="dynamic", hide_index=True, width="stretch",
            column_config={
                "name": st.column_config.TextColumn("name", help=_help(Tier, "name"), required=True),
                "cpu": st.column_config.NumberColumn("cpu", help=_help(Tier, "cpu")),
                "ram_gb": st.column_config.NumberColumn("ram GB", help=_help(Tier, "ram_gb")),
                "bandwidth_gbps": st.column_config.NumberColumn("net Gbps", help=_help(Tier, "bandwidth_gbps")),
                "iops": st.column_config.NumberColumn("IOPS", help=_help(Tier, "iops"), format="%d"),
                "cost": st.column_config.NumberColumn("$/h", help=_help(Tier, "cost"), format="%.3f"),
            },
        )
        tiers = _tiers_from_table(table)
        slots["tiers"] = st.empty()

    with sb.expander(SECTIONS["node_counts"]):
        text = st.text_input("Node counts H", ", ".join(str(n) for n in base.node_counts), key=k("nodes"),
                             help=Scenario.model_fields["node_counts"].description + " Separate them with commas.")
        node_counts, err = parse_node_counts(text)
        if err:
            errors["node_counts"] = [err]
        slots["node_counts"] = st.empty()

    co = base.coefficients
    with sb.expander(SECTIONS["coefficients"]):
        cols = st.columns(2)
        coeffs = {}
        for n, name in enumerate(Coefficients.model_fields):
            value = float(getattr(co, name))
            coeffs[name] = cols[n % 2].number_input(
                name, min_value=0.0, value=value, step=_step(value), format="%g", key=k(f"co_{name}"),
                help=_help(Coefficients, name),
            )
        slots["coefficients"] = st.empty()

    w = base.weights
    with sb.expander(SECTIONS["weights"]):
        weights = {}
        for name in Weights.model_fields:
            value = float(getattr(w, name))
            top = max(4 * value, 1.0) if name != "delta" else max(4 * value, 0.01)
            weights[name] = st.slider(name, 0.0, top, value, step=top / 200, format="%g", key=k(f"w_{name}"),
                                      help=_help(Weights, name))
        slots["weights"] = st.empty()

    with sb.expander(SECTIONS["sla"], expanded=True):
        sla = {
            "max_latency": st.slider("Max latency", 0.1, max(50.0, 3 * base.sla.max_latency), float(base.sla.max_latency),
                                     step=0.1, key=k("sla_lat"), help=_help(SLA, "max_latency")),
            "throughput_buffer": st.slider("Throughput buffer", 0.5, 3.0, float(base.sla.throughput_buffer), step=0.05,
                                           key=k("sla_buf"), help=_help(SLA, "throughput_buffer")),
        }
        slots["sla"] = st.empty()

    wl = base.workload
    with sb.expander(SECTIONS["workload"]):
        read_ratio = st.slider("Read ratio", 0.0, 1.0, float(wl.read_ratio), step=0.01, key=k("read"),
                               help=_help(Workload, "read_ratio"))
        tpi = st.number_input("Throughput per intensity", min_value=0.0, value=float(wl.throughput_per_intensity),
                              step=10.0, format="%g", key=k("tpi"), help=_help(Workload, "throughput_per_intensity"))
        st.caption("The trace as phases: each row holds one intensity for a number of steps.")
        phase_table = st.data_editor(
            phases(wl.intensities), key=k("phases"), num_rows="dynamic", hide_index=True, width="stretch",
            column_config={
                "intensity": st.column_config.NumberColumn("intensity", help=_help(Workload, "intensities"), min_value=0.0),
                "steps": st.column_config.NumberColumn("steps", help="How many consecutive steps hold this intensity.",
                                                       min_value=0, step=1, format="%d"),
            },
        )
        trace, err = trace_from_phases(phase_table)
        if err:
            errors["workload"] = [err]
        else:
            st.caption(f"{len(trace)} steps, mean intensity {sum(trace) / len(trace):.4g}")
        slots["workload"] = st.empty()

    ctrl = base.control
    with sb.expander(SECTIONS["control"]):
        node_options = node_counts or list(base.node_counts)
        tier_options = [t["name"] for t in tiers if isinstance(t.get("name"), str)] or list(base.tier_names)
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
        slots["control"] = st.empty()

    if not errors:
        data = {
            "name": base.name,
            "node_counts": node_counts, "tiers": tiers, "coefficients": coeffs, "weights": weights, "sla": sla,
            "workload": {"intensities": trace, "read_ratio": read_ratio, "throughput_per_intensity": tpi},
            "control": {"start_nodes": start_nodes, "start_tier": start_tier,
                        "node_move_penalty": node_pen, "tier_move_penalty": tier_pen},
        }
        try:
            candidate = Scenario.model_validate(data)
        except ValidationError as exc:
            errors = _section_errors(exc)
        else:
            s.scenario = candidate

    for section, messages in errors.items():
        slots[section].error("\n\n".join(messages), icon=":material/error:")
    if errors:
        where = ", ".join(SECTIONS[sec] for sec in errors)
        banner.warning(f"Fix the highlighted field in {where}. The pages show the last valid scenario.",
                       icon=":material/warning:")

    _files(s)
    return s.scenario


def _step(value: float) -> float:
    if value <= 0:
        return 0.1
    return float(10 ** math.floor(math.log10(value)) / 10)


def _files(s) -> None:
    sb = st.sidebar
    sb.divider()
    scenario: Scenario = s.scenario
    sb.download_button("Download scenario JSON", scenario.to_json(), file_name=f"{_slug(scenario.name)}.json",
                       mime="application/json", width="stretch", icon=":material/download:")
    upload = sb.file_uploader("Load a scenario JSON", type=["json"], key=f"upload@{s.gen}",
                              help="A file written by this tool or by `python -m scaling_plane scenario`.")
    if upload is not None:
        try:
            loaded = parse_scenario(upload.getvalue(), source=upload.name)
        except ScenarioError as exc:
            sb.error(str(exc), icon=":material/error:")
        else:
            _adopt(loaded)
            st.rerun()


def _slug(name: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_" else "-" for c in name.lower())
    return keep.strip("-") or "scenario"
