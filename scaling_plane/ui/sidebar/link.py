"""Where a session's scenario starts (the page link's, else the first preset) and how every run writes it back into the page URL."""

from __future__ import annotations

import streamlit as st

from ...model import share
from ...model.scenario import Scenario, load_preset, preset_names
from .. import state


def _state():
    s = st.session_state
    if state.BASE not in s:
        s[state.PRESET], s[state.BASE], s[state.SHARE_ERROR] = _opened_link(st.query_params.to_dict())
        s[state.SCENARIO] = s[state.BASE]
        s[state.GEN] = 0
    if state.KEPT not in s:
        s[state.KEPT] = {}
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
    key = (s[state.PRESET], s[state.SCENARIO])
    if s.get(state.SHARE_LINK) is None or s[state.SHARE_LINK][0] != key:  # a long trace takes a while: once per scenario
        query = share.to_query(s[state.SCENARIO], s[state.PRESET])
        fits = share.link_fits(query)
        s[state.SHARE_LINK] = (key, query if fits else {share.PRESET: s[state.PRESET]}, None if fits else share.query_length(query))
    _, query, too_long = s[state.SHARE_LINK]
    current = st.query_params.to_dict()
    wanted = {**{name: v for name, v in current.items() if not share.is_ours(name)}, **query}
    if wanted != current:
        st.query_params.from_dict(wanted)
    return too_long
