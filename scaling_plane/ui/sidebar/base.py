"""The base scenario the controls start from: adopting a new one, from a preset or Reset."""

from __future__ import annotations

import streamlit as st

from ...model.scenario import load_preset
from .. import state
from ..frame import adopt


def _on_preset() -> None:
    s = st.session_state
    s[state.PRESET] = s[state.PRESET_CHOICE]
    adopt(load_preset(s[state.PRESET]))


def _on_reset() -> None:
    adopt(load_preset(st.session_state[state.PRESET]))
