"""The workload's trace: typed in as phases, generated, or imported from a CSV file."""

from __future__ import annotations

import streamlit as st
from pydantic import ValidationError

from ...model.scenario import Scenario, Source, Workload, error_messages
from ...model.traces import GENERATOR_LABELS, GENERATORS, MAX_STEPS, TraceError, generate
from .. import cache
from ..frame import escape_markdown
from .inputs import _help, _setting_input
from .parse import phases, trace_from_phases

TRACE_MODES = ("Phases", "Generator", "CSV file")


Traced = tuple[list[float] | None, Source | None, str | None]
"""A trace editor's result: the trace, where it came from (None: typed in), or an error instead."""


def _trace_controls(base: Scenario, k) -> Traced:
    """The trace (typed in as phases, generated, or imported), where it came from, or an error."""
    was = base.provenance.trace
    generated = was is not None and was.kind == "generator" and was.generator is not None
    start = 1 if generated and was.generator.kind != "phases" else 2 if was is not None and was.kind == "file" else 0
    mode = st.radio("Trace", TRACE_MODES, index=start, horizontal=True, key=k("trace_mode"),
                    help="Type the trace in as phases, generate one, or import request rates from a CSV file.")
    if mode == "Phases":
        return _phase_trace(base, k)
    if mode == "Generator":
        return _generated_trace(was.generator if generated and was.generator.kind != "phases" else None, k)
    return _imported_trace(base, was if was is not None and was.kind == "file" else None, k)


def _phase_trace(base: Scenario, k) -> Traced:
    """The trace typed in as a table of phases, each one intensity held for some steps."""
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


def _generated_trace(current, k) -> Traced:
    """A generated trace: a generator and its settings, starting from `current` (the base's generator, if any)."""
    kinds = [kind for kind in GENERATORS if kind != "phases"]  # phases have their own editor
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


def _imported_trace(base: Scenario, kept: Source | None, k) -> Traced:
    """A trace read from an uploaded CSV file; until one is uploaded, the base's own (`kept`: its file)."""
    upload = st.file_uploader("Trace CSV", type=["csv", "txt"], key=k("trace_file"),
                              help="One column of request rates, or a timestamp and one or more counts; "
                                   "empty cells are filled by interpolation.")
    if upload is None:
        st.caption(f"Keeping the current trace{f' (from {escape_markdown(kept.name)})' if kept else ''}; "
                   "upload a file to replace it.")
        return list(base.workload.intensities), kept, None
    data = upload.getvalue()
    try:
        columns, rows = cache.trace_layout(data, upload.name)
        if not columns:
            cache.read_trace_csv(data, upload.name, None, None, None)  # raises the message naming the problem
        column = st.selectbox("Column", columns, key=k("trace_column"))
        steps, scale = _import_settings(rows, upload.file_id, k)
        imported = cache.read_trace_csv(data, upload.name, column, None if steps == rows else int(steps), scale)
    except TraceError as exc:
        return None, None, str(exc)
    if rows > MAX_STEPS and steps == MAX_STEPS:
        st.caption(f"The file has {rows:,} rows, more than the {MAX_STEPS:,} steps a trace may hold, so it was "
                   f"resampled to {MAX_STEPS:,} steps (the mean of each run of rows). Set Steps to choose another "
                   "length.")
    st.caption(escape_markdown(imported.describe()))
    return list(imported.intensities), Source.imported(imported), None


def _import_settings(rows: int, file_id: str, k) -> tuple[int, tuple[float, float] | None]:
    """How many steps an imported file of `rows` rows becomes, and the intensity range it is scaled onto (or None)."""
    c1, c2 = st.columns(2, vertical_alignment="bottom")
    # One step per row by default, capped at what a trace may hold; keyed by the file, so a new
    # file starts from its own row count.
    steps = c1.number_input("Steps", 1, MAX_STEPS, min(max(rows, 1), MAX_STEPS), step=1,
                            key=k(f"trace_steps_{file_id}"),
                            help=f"Resample to this many steps (bin means when shrinking, interpolation when "
                                 f"stretching). The file's {rows:,} rows give one step each, up to "
                                 f"{MAX_STEPS:,}.")
    scaled = c2.checkbox("Scale", value=True, key=k("trace_scaled"),
                         help="Map the trace's minimum and maximum onto an intensity range.")
    if not scaled:
        return steps, None
    c3, c4 = st.columns(2)
    low = c3.number_input("Low", 0.0, None, 20.0, step=10.0, format="%g", key=k("trace_low"))
    high = c4.number_input("High", 0.0, None, 200.0, step=10.0, format="%g", key=k("trace_high"))
    return steps, (low, high)
