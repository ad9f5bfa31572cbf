"""The base scenario the controls start from: adopting a new one, from a preset or Reset."""

from __future__ import annotations

import streamlit as st

from ...model.scenario import load_preset
from ..frame import adopt


def _on_preset() -> None:
    s = st.session_state
    s.preset = s["preset_choice"]
    adopt(load_preset(s.preset))


def _on_reset() -> None:
    adopt(load_preset(st.session_state.preset))
