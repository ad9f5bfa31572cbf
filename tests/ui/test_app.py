"""Every page through Streamlit's AppTest: renders, reacts to the sidebar, survives bad edits."""

import json
from pathlib import Path

import pytest

from scaling_plane import figures, load_preset
from tests.support.app import EXPORT, OVERVIEW, PAGES, POLICIES, SURFACES, app, chart

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("page", PAGES, ids=["overview", "surfaces", "policies", "export"])
def test_page_renders_without_error(page):
    at = app(page)
    assert not at.error
    assert at.title[0].value


@pytest.mark.slow
def test_every_page_draws_charts():
    counts = {page: len(app(page).get("plotly_chart")) for page in PAGES[:3]}
    assert counts == {OVERVIEW: 1, SURFACES: 2, POLICIES: 2}  # tabbed pages draw only their open tab


@pytest.mark.slow
def test_surface_tabs_draw_their_own_charts():
    at = app(SURFACES)
    assert {c.proto.id.split("chart-")[1] for c in at.get("plotly_chart")} == {"objective_heatmap", "feasibility_heatmap"}
    at.session_state["surface_tab"] = "Cost, latency, throughput, coordination"
    at.run()
    assert {c.proto.id.split("chart-")[1] for c in at.get("plotly_chart")} == {
        "cost_heatmap", "latency_heatmap", "throughput_heatmap", "coordination_heatmap"}
    at.session_state["surface_tab"] = "3D surface"
    at.run()
    assert [c.proto.id.split("chart-")[1] for c in at.get("plotly_chart")] == ["latency_surface_3d"]
    at.selectbox(key="surface_3d_metric").set_value("objective").run()
    assert not at.exception
    assert json.loads(at.get("plotly_chart")[0].proto.spec)["data"][0]["type"] == "surface"


def test_overview_substitutes_the_values_in_the_formulas():
    at = app()
    latex = " ".join(e.value for e in at.latex)
    sla = load_preset().sla
    assert rf"\le {sla.max_latency:g}" in latex and rf"T \ge {sla.throughput_buffer:g}" in latex
    at.slider(key="sla_lat@0").set_value(6.5).run()
    assert r"\le 6.5" in " ".join(e.value for e in at.latex)


@pytest.mark.slow
def test_a_slider_changes_the_policies_drawn():
    at = app(POLICIES)
    before = chart(at, "latency_over_time")
    max_line = [s for s in before["layout"]["shapes"] if s.get("y0") == s.get("y1")][0]["y0"]
    assert max_line == load_preset().sla.max_latency
    at.slider(key="sla_lat@0").set_value(2.5).run()
    assert not at.exception
    after = chart(at, "latency_over_time")
    assert [s for s in after["layout"]["shapes"] if s.get("y0") == s.get("y1")][0]["y0"] == 2.5
    assert after["data"] != before["data"]  # the policies take other paths under a tighter limit
    assert at.session_state["scenario"].sla.max_latency == 2.5


def test_intensity_slider_changes_the_workload_dependent_heatmaps():
    at = app(SURFACES)
    before = chart(at, "objective_heatmap")
    at.slider(key="surface_intensity").set_value(200.0).run()
    after = chart(at, "objective_heatmap")
    assert after["data"][0]["z"] != before["data"][0]["z"]
    assert "200" in after["layout"]["title"]["text"]
    at.session_state["surface_tab"] = "Cost, latency, throughput, coordination"
    at.run()
    cost_at_200 = chart(at, "coordination_heatmap")["data"][0]["z"], chart(at, "cost_heatmap")["data"][0]["z"]
    at.slider(key="surface_intensity").set_value(20.0).run()
    assert chart(at, "coordination_heatmap")["data"][0]["z"] != cost_at_200[0]  # K depends on the workload
    assert chart(at, "cost_heatmap")["data"][0]["z"] == cost_at_200[1]  # cost does not


@pytest.mark.slow
def test_policies_time_series_tabs():
    at = app(POLICIES)
    drawn = lambda: [c.proto.id.split("chart-")[1] for c in at.get("plotly_chart")]  # noqa: E731
    assert drawn() == ["policy_animation", "latency_over_time"]
    for label, stem in (("Throughput against demand", "throughput_over_time"), ("Cost", "cost_over_time"),
                        ("Objective", "objective_over_time")):
        at.session_state["over_time_tab"] = label
        at.run()
        assert not at.exception and drawn() == ["policy_animation", stem]
    spec = chart(at, "objective_over_time")
    assert {t["name"] for t in spec["data"]} >= {"DiagonalScale", "Horizontal-only", "Vertical-only"}


def test_decision_explainer_follows_the_step():
    at = app(POLICIES)
    at.slider(key="explain_step").set_value(20).run()
    text = " ".join(m.value for m in at.markdown)
    assert "At step **20** (intensity 160" in text


@pytest.mark.parametrize("page", PAGES, ids=["overview", "surfaces", "policies", "export"])
def test_invalid_tier_edit_shows_an_error_and_keeps_the_last_valid_scenario(page):
    at = app(page)
    drawn = len(at.get("plotly_chart"))
    good = at.session_state["scenario"]
    at.session_state["tiers@0"] = {"edited_rows": {1: {"cpu": 0}}, "added_rows": [], "deleted_rows": []}
    at.run()
    assert not at.exception
    messages = " ".join(e.value for e in at.error)
    assert "tier row 2.cpu: must be > 0" in messages
    assert any("last valid scenario" in w.value for w in at.warning)
    assert at.session_state["scenario"] == good
    assert len(at.get("plotly_chart")) == drawn  # the page still draws the last valid scenario


def test_duplicate_tier_name_is_named():
    at = app()
    at.session_state["tiers@0"] = {"edited_rows": {2: {"name": "small"}}, "added_rows": [], "deleted_rows": []}
    at.run()
    assert not at.exception
    assert "tier names must be unique ('small' appears twice)" in " ".join(e.value for e in at.error)


def test_adding_a_tier_row_grows_the_plane():
    at = app(SURFACES)
    row = {"name": "2xlarge", "cpu": 32, "ram_gb": 128, "bandwidth_gbps": 25, "iops": 40000, "cost": 3.2}
    at.session_state["tiers@0"] = {"edited_rows": {}, "added_rows": [row], "deleted_rows": []}
    at.run()
    assert not at.exception and not at.error
    assert at.session_state["scenario"].tier_names[-1] == "2xlarge"
    assert chart(at, "objective_heatmap")["data"][0]["x"][-1] == "2xlarge"


@pytest.mark.slow
def test_bad_node_counts_and_trace_are_reported_where_they_are():
    at = app()
    at.text_input(key="nodes@0").set_value("1, 4, 2").run()
    assert "strictly increasing" in " ".join(e.value for e in at.error)
    at.text_input(key="nodes@0").set_value("1, two").run()
    assert "whole numbers" in " ".join(e.value for e in at.error)
    at.text_input(key="nodes@0").set_value("1, 2, 4, 8, 16").run()
    assert not at.error and at.session_state["scenario"].node_counts == (1, 2, 4, 8, 16)
    at.session_state["phases@0"] = {"edited_rows": {0: {"steps": None}}, "added_rows": [], "deleted_rows": []}
    at.run()
    assert "phase row 1" in " ".join(e.value for e in at.error)


@pytest.mark.slow
def test_reset_restores_the_preset_and_pages_keep_the_scenario():
    at = app()
    at.slider(key="sla_lat@0").set_value(4.0).run()
    at.switch_page(POLICIES).run()
    assert at.session_state["scenario"].sla.max_latency == 4.0  # changing pages keeps the scenario
    at.button[0].click().run()  # "Reset to preset"
    assert at.session_state["scenario"] == load_preset()
    assert at.slider(key="sla_lat@1").value == load_preset().sla.max_latency


def test_export_downloads_follow_the_scenario():
    at = app(EXPORT)
    urls = lambda: {b.proto.label: b.proto.url for b in at.get("download_button")}  # noqa: E731
    before = urls()
    assert {"Summary CSV", "Scenario JSON", "Download scenario JSON", "DiagonalScale steps CSV"} <= set(before)
    assert {f"{stem}.png" for stem in figures.DASHBOARD_FIGURES} <= set(before)  # one button per figure
    at.slider(key="sla_lat@0").set_value(5.0).run()
    after = urls()
    assert after["Summary CSV"] != before["Summary CSV"] and after["Scenario JSON"] != before["Scenario JSON"]


@pytest.mark.slow
def test_uploading_a_scenario_replaces_it_and_a_bad_file_is_explained():
    at = app()
    mine = load_preset().updated(name="mine", sla={"max_latency": 7.5, "throughput_buffer": 1.2})
    at.file_uploader(key="upload@0").set_value(("mine.json", mine.to_json().encode(), "application/json")).run()
    assert not at.exception
    assert at.session_state["scenario"] == mine
    assert at.slider(key="sla_lat@1").value == 7.5  # the controls start from the loaded file

    before = at.session_state["scenario"]
    at.file_uploader(key="upload@1").set_value(("bad.json", b'{"name": "x", "node_counts": [2, 1]}', "application/json")).run()
    assert not at.exception
    text = " ".join(e.value for e in at.error)
    assert "bad.json" in text and "node_counts" in text and "strictly increasing" in text
    assert at.session_state["scenario"] == before

    at.file_uploader(key="upload@1").set_value(("junk.json", b"\x89PNG\x00\x01", "application/json")).run()
    assert not at.exception and "junk.json is not text: a scenario file is JSON in UTF-8" in " ".join(e.value for e in at.error)


def test_preset_picker_lists_the_paper_first():
    at = app()
    assert at.selectbox(key="preset_choice").options[0] == "paper"


def test_an_edited_scenario_is_marked_as_such():
    at = app()
    assert at.subheader[0].value == "Headline: scenario *paper*"
    at.slider(key="sla_buf@0").set_value(1.5).run()
    assert at.subheader[0].value == "Headline: scenario *paper (edited)*"


@pytest.mark.slow
def test_surfaces_open_at_the_peak_and_export_follows_the_chosen_intensity():
    at = app(SURFACES)
    peak = max(load_preset().workload.intensities)
    assert at.slider(key="surface_intensity").value == peak
    assert f"intensity {peak:g}" in chart(at, "objective_heatmap")["layout"]["title"]["text"]
    at.slider(key="surface_intensity").set_value(120.0).run()
    at.switch_page(EXPORT).run()
    assert "drawn at intensity 120" in " ".join(c.value for c in at.caption)
    at.switch_page(SURFACES).run()
    assert at.slider(key="surface_intensity").value == 120.0  # the choice survives a page change
