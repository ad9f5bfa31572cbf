"""The base scenario the controls start from: adopting a new one, from a preset or Reset."""

from __future__ import annotations

import streamlit as st

from ...model.scenario import Scenario, load_preset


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


def _on_reset() -> None:
    adopt(load_preset(st.session_state.preset))
