"""What every page starts with: the scenario drawn by app.py's sidebar."""

from __future__ import annotations

import re

import streamlit as st

from ..model.scenario import Scenario, load_preset
from . import routing, state


def current_scenario(page: str) -> Scenario:
    """The scenario of this session, as the sidebar left it; `page` is the calling page's `__file__`,
    which a run that came without app.py's router goes back to through it (routing.through_router)."""
    routing.through_router(page)
    leave_tour()
    return st.session_state[state.SCENARIO]


def enter_tour(preset: str, scenario: Scenario) -> None:
    """Make a tour step's scenario the session's (the learner's own is kept aside the first time),
    and rerun so the sidebar shows it."""
    s = st.session_state
    if state.TOUR_SAVED not in s:
        s[state.TOUR_SAVED] = (s[state.PRESET], s[state.BASE], s[state.SCENARIO])
    if s[state.BASE] != scenario:
        adopt(scenario, preset)
        st.rerun()


def leave_tour(rerun: bool = True) -> None:
    """Give back the scenario the learner had before the tour (after it ends, or on any other page),
    and rerun so the sidebar shows it (unless the caller is about to switch pages)."""
    s = st.session_state
    saved = s.pop(state.TOUR_SAVED, None)
    if saved is not None:
        preset, base, scenario = saved
        adopt(base, preset, scenario)
        if rerun:
            st.rerun()


def adopt(base: Scenario, preset: str | None = None, scenario: Scenario | None = None) -> None:
    """Make `base` the sidebar's new base (and `preset` its preset): every control starts again
    from it, and the pages show `scenario` (by default the base itself) until the next edit."""
    s = st.session_state
    if preset is not None:
        s[state.PRESET] = preset
    s[state.BASE] = base
    s[state.SCENARIO] = base if scenario is None else scenario
    s[state.GEN] += 1
    s[state.KEPT] = {}  # values of hidden controls belong to the old base


WORD_JOINER = "\u2060"  # invisible; splits a pattern without changing what the reader sees
_LINE_START = re.compile(r"^([#>+-])|^(\d+)([.)])(?=\s|$)")  # a heading, quote, list item or numbered item


def escape_markdown(text: object) -> str:
    """`text` that came from a user (a scenario or tier name, a file name or column, a message
    quoting input) made literal wherever Streamlit renders Markdown: st.markdown, captions,
    alerts, headers, help tooltips. A scenario named `![x](http://example.invalid/p.png)` or
    `[click](javascript:alert(1))` then shows those characters instead of an image or a link.

    Backslashes escape what the Markdown parser reads: emphasis, code, strikethrough, math,
    links, images, tables, HTML tags and autolinks, entities, and a heading, quote or list
    marker at the start. Streamlit also rewrites parsed text, where escapes don't reach: it
    links bare URLs and e-mail addresses and turns :shortcodes: into emoji, icons and colours;
    an invisible word joiner after a colon, after `www` and before `@` breaks those patterns.
    (It also draws a lone `->` or `<=` as an arrow or a sign; that changes no meaning, and
    the A/B page's changes, written `13.2 -> 8`, are meant to be drawn so.)
    Newlines become spaces. Everything else is left as it is (a colon before a space, an
    underscore inside a word, a full stop), so ordinary messages read the same in the source
    that AppTest sees as on the page. Raw HTML is not rendered anyway (no unsafe_allow_html).
    """
    text = re.sub(r"\s*[\r\n]+\s*", " ", str(text)).strip()
    text = re.sub(r"[\\`*~$\[\]|]", r"\\\g<0>", text)
    text = re.sub(r"_(?![^\W_])|(?<![^\W_])_", r"\\_", text)  # not inside a word, where it can't emphasise
    text = re.sub(r"<(?=[A-Za-z/!?])", r"\\<", text)
    text = re.sub(r"&(?=[#A-Za-z])", r"\\&", text)
    text = _LINE_START.sub(lambda m: f"\\{m[1]}" if m[1] else f"{m[2]}\\{m[3]}", text)
    text = re.sub(r":(?=\S)", ":" + WORD_JOINER, text)
    text = re.sub(r"(?i)www(?=\.)", lambda m: m[0] + WORD_JOINER, text)
    return text.replace("@", WORD_JOINER + "@")


def scenario_title() -> str:
    """The scenario's name, marked when the sidebar has changed it since it was loaded, or when
    it carries a preset's name without being that preset (opened from a link to an edit)."""
    s = st.session_state
    edited = s[state.SCENARIO] != s[state.BASE] or (s[state.SCENARIO].name == s[state.PRESET] and s[state.SCENARIO] != load_preset(s[state.PRESET]))
    return f"{s[state.SCENARIO].name} (edited)" if edited else s[state.SCENARIO].name


def surface_intensity(scenario: Scenario) -> float:
    """The intensity the workload-dependent surfaces are drawn at: the user's last choice on
    the Surfaces page, else the trace's peak, where the best and the feasible optimum part ways.

    Kept under its own key: Streamlit drops a widget's state on pages that don't draw it.
    """
    return float(st.session_state.get(state.CHOSEN_INTENSITY, max(scenario.workload.intensities)))


def remember_intensity() -> None:
    st.session_state[state.CHOSEN_INTENSITY] = st.session_state[state.SURFACE_INTENSITY]


LATENCY_MODEL_TEXT = {
    "static": "latency does not depend on load (the paper's surfaces)",
    "queueing": "latency grows as L / (1 - u) with utilization u (M/M/1)",
    "mmc": "latency follows an M/M/c queue with one server per node",
}


def model_note(scenario: Scenario) -> str:
    """One line on the modelling choices that change what the policies face."""
    c = scenario.control
    parts = [LATENCY_MODEL_TEXT[scenario.latency_model]]
    if c.horizontal_delay or c.vertical_delay:
        steps = lambda n: f"{n} step" + ("" if n == 1 else "s")  # noqa: E731
        parts.append(f"a node-count change takes {steps(c.horizontal_delay)} and a tier change "
                     f"{steps(c.vertical_delay)}, the old configuration serving at {c.transition_capacity:.0%} meanwhile")
    else:
        parts.append("moves take effect at once")
    if c.hysteresis:
        parts.append(f"local-search policies move only for a gain above {c.hysteresis:g}")
    return "Model: " + "; ".join(parts) + "."


def provenance_note(scenario: Scenario) -> str:
    """Where the trace, the tiers and the coefficients came from, in one line."""
    def say(source) -> str:
        if source is None:
            return "not recorded"
        text = f"{source.kind.replace('_', ' ')} {source.name}".strip()
        return f"{text} ({source.detail})" if source.detail else text

    p = scenario.provenance
    return f"Trace: {say(p.trace)}. Tiers: {say(p.tiers)}. Coefficients: {say(p.coefficients)}."
