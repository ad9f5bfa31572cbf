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
keep their last value (`s[state.KEPT]`), else the base's.

The page URL carries the current scenario (scaling_plane.share): a session opened
from a link starts from the link's scenario, and every run writes the scenario
back, so a reload, a bookmark or a page change keeps the view.
"""

from __future__ import annotations

import streamlit as st
from pydantic import ValidationError

from ...model.scenario import Scenario, carry_provenance, preset_names
from .. import state
from ..frame import escape_markdown
from .base import _on_preset, _on_reset, adopt
from .files import _files
from .inputs import _Form
from .link import _state, _write_link
from .parse import SECTIONS, Invalid, _section_errors, parse_node_counts, phases, trace_from_phases
from .sections import SECTION_CONTROLS

# adopt (the calibrate page), phases, trace_from_phases and _section_errors (tests) are read from here too
__all__ = ["scenario_sidebar", "adopt", "Invalid", "SECTIONS", "phases", "trace_from_phases", "parse_node_counts",
           "_section_errors"]


def scenario_sidebar() -> Scenario:
    """Draw the scenario controls; return the scenario every page should use."""
    s = _state()
    form = _Form(s, s[state.BASE])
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
            s[state.SCENARIO] = candidate

    for section, messages in errors.items():
        slots[section].error("\n\n".join(map(escape_markdown, messages)), icon=":material/error:")
    if errors:
        where = ", ".join(SECTIONS[sec] for sec in errors)
        banner.warning(f"Fix the highlighted field in {where}. The pages show the last valid scenario.",
                       icon=":material/warning:")

    _files(s, _write_link(s))
    return s[state.SCENARIO]


def _preset_controls(s):
    """The header, a bad link's reason, the preset picker and Reset; returns the slot for the banner."""
    sb = st.sidebar
    sb.header("Scenario")
    if s.get(state.SHARE_ERROR):
        sb.error(escape_markdown(s.pop(state.SHARE_ERROR)), icon=":material/link_off:")
    names = preset_names()
    if s.get(state.PRESET_CHOICE, s[state.PRESET]) != s[state.PRESET]:  # the preset was set from elsewhere (the tour)
        s[state.PRESET_CHOICE] = s[state.PRESET]
    sb.selectbox("Preset", names, index=names.index(s[state.PRESET]), key=state.PRESET_CHOICE, on_change=_on_preset,
                 help="A bundled scenario to start from; the paper's setup comes first.")
    sb.button("Reset to preset", on_click=_on_reset, width="stretch",
              help="Throw away every edit and restore the chosen preset.")
    return sb.empty()
