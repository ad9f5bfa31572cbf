import copy
import json
import math
import re

import pytest

from scaling_plane import (
    Scenario,
    Tier,
    preset_names,
    simulate,
)
from scaling_plane.data import price_sheets
from scaling_plane.data.price_sheets import PriceSheetError
from scaling_plane.model.scenario import paper_trace

RAW = json.loads(price_sheets._raw())


def sheet_text(edit):
    """The bundled file as JSON text after `edit(data)` changed a deep copy of it."""
    data = copy.deepcopy(RAW)
    edit(data)
    return json.dumps(data)


def test_the_data_file_loads_and_validates():
    parsed = price_sheets.parse(json.dumps(RAW))
    assert [f.key for f in parsed.families] == price_sheets.families()
    assert parsed.schema_version == 1


def test_the_issue_asks_for_three_families_from_two_providers_with_a_memory_optimised_one():
    sheets = [price_sheets.family(k) for k in price_sheets.families()]
    assert len(sheets) >= 3
    assert len({s.provider for s in sheets}) >= 2
    assert any("memory" in s.purpose for s in sheets)
    assert sum(s.purpose == "general purpose" for s in sheets) >= 2


@pytest.mark.parametrize("key", price_sheets.families())
def test_every_family_has_four_or_more_growing_sizes_with_positive_figures(key):
    sheet = price_sheets.family(key)
    assert len(sheet.sizes) >= 4
    for smaller, larger in zip(sheet.sizes, sheet.sizes[1:]):
        assert larger.vcpu > smaller.vcpu
        assert larger.hourly_usd > smaller.hourly_usd
    for size in sheet.sizes:
        for value in (size.vcpu, size.memory_gb, size.network_gbps, size.iops, size.hourly_usd):
            assert value > 0 and math.isfinite(value)


@pytest.mark.parametrize("key", price_sheets.families())
def test_every_family_says_where_each_kind_of_figure_came_from_and_when(key):
    sheet = price_sheets.family(key)
    assert sheet.date_read.isoformat() == "2026-12-12"
    for kind in price_sheets.FIGURE_KINDS:
        src = getattr(sheet.sources, kind)
        assert src.url.startswith("https://")
        assert src.checked_against
        assert src.verified or src.reason
    for note in sheet.notes.model_dump().values():
        assert len(note) > 20
    assert sheet.currency == "USD" and sheet.region and sheet.pricing


@pytest.mark.parametrize("key", price_sheets.families())
def test_tiers_are_the_sizes_smallest_first(key):
    sheet = price_sheets.family(key)
    tiers = price_sheets.tiers(key)
    assert all(isinstance(t, Tier) for t in tiers)
    assert [t.name for t in tiers] == [s.name for s in sheet.sizes]
    assert [t.cost for t in tiers] == [s.hourly_usd for s in sheet.sizes]
    assert [t.cpu for t in tiers] == sorted(t.cpu for t in tiers)
    assert [(t.ram_gb, t.bandwidth_gbps, t.iops) for t in tiers] == [
        (s.memory_gb, s.network_gbps, s.iops) for s in sheet.sizes]


@pytest.mark.parametrize("key", price_sheets.families())
def test_tiers_make_a_scenario_that_simulates(key):
    tiers = price_sheets.tiers(key)
    scenario = Scenario(
        name=f"price sheet {key}",
        node_counts=(1, 2, 4, 8),
        tiers=tiers,
        workload={"intensities": paper_trace()},
        control={"start_nodes": 2, "start_tier": tiers[1].name},
    )
    runs = simulate(scenario)
    assert set(runs) == set(scenario.policies.compare)
    for run in runs.values():
        assert math.isfinite(run.summary["avg_cost"]) and run.summary["avg_cost"] > 0


def size(key, name):
    return next(s for s in price_sheets.family(key).sizes if s.name == name)


def test_spot_checks_of_published_aws_figures():
    m = size("aws-m6i", "m6i.xlarge")
    assert (m.vcpu, m.memory_gb, m.hourly_usd) == (4, 16, 0.192)
    assert (m.network_gbps, m.network_burst_gbps) == (1.562, 12.5)
    assert (m.iops, m.iops_burst) == (6000, 40000)
    big = size("aws-m6i", "m6i.8xlarge")
    assert (big.vcpu, big.memory_gb, big.network_gbps, big.iops, big.hourly_usd) == (32, 128, 12.5, 40000, 1.536)
    r = size("aws-r6i", "r6i.large")
    assert (r.vcpu, r.memory_gb, r.network_gbps, r.iops, r.hourly_usd) == (2, 16, 0.781, 3600, 0.126)
    assert size("aws-r6i", "r6i.8xlarge").hourly_usd == 2.016


def test_spot_checks_of_published_azure_figures():
    d = size("azure-dsv5", "Standard_D4s_v5")
    assert (d.vcpu, d.memory_gb, d.network_gbps, d.iops, d.iops_burst, d.hourly_usd) == (4, 16, 12.5, 6400, 20000, 0.192)
    big = size("azure-dsv5", "Standard_D32s_v5")
    assert (big.network_gbps, big.iops, big.hourly_usd) == (16.0, 51200, 1.536)


def test_an_unknown_key_names_the_known_ones():
    with pytest.raises(PriceSheetError) as exc:
        price_sheets.family("gcp-n2-standard")
    assert isinstance(exc.value, ValueError)
    message = str(exc.value)
    assert "'gcp-n2-standard'" in message
    for key in price_sheets.families():
        assert key in message
    with pytest.raises(ValueError, match="aws-m6i"):
        price_sheets.tiers("nope")
    with pytest.raises(ValueError, match="aws-m6i"):
        price_sheets.describe("nope")


@pytest.mark.parametrize("key", price_sheets.families())
def test_describe_is_one_line_with_provider_family_region_and_date(key):
    sheet = price_sheets.family(key)
    line = price_sheets.describe(key)
    assert "\n" not in line
    for part in (sheet.provider, sheet.family, sheet.region, "read 2026-12-12"):
        assert part in line


def test_source_is_ready_for_scenario_provenance():
    src = price_sheets.source("aws-m6i")
    assert src["kind"] == "price_sheet" and src["name"] == "aws-m6i"
    assert src["detail"] == price_sheets.describe("aws-m6i")
    assert re.fullmatch(r"[0-9a-f]{64}", src["sha256"])


def first_family(data):
    return data["families"][0]


@pytest.mark.parametrize(("edit", "expected"), [
    (lambda d: first_family(d)["sizes"].reverse(), "sizes must grow in vCPU and price"),
    (lambda d: first_family(d)["sizes"][2].update(hourly_usd=0.1), "sizes must grow in vCPU and price"),
    (lambda d: first_family(d).update(sizes=first_family(d)["sizes"][:3]), "at least 4"),
    (lambda d: first_family(d)["sizes"][0].update(iops=0), "sizes[0].iops: must be > 0"),
    (lambda d: first_family(d)["sizes"][0].update(iops_burst=100), "iops_burst is below iops"),
    (lambda d: first_family(d)["sources"]["price"].update(verified=False), "an unverified source needs a reason"),
    (lambda d: first_family(d)["sources"].pop("iops"), "sources.iops: is required"),
    (lambda d: first_family(d).update(date_read="last week"), "date_read"),
    (lambda d: first_family(d).update(colour="blue"), "colour: is not a known field"),
    (lambda d: d["families"].append(copy.deepcopy(first_family(d))), "family keys must be unique"),
])
def test_bad_price_sheets_are_rejected_with_a_readable_message(edit, expected):
    with pytest.raises(PriceSheetError, match=re.escape(expected)):
        price_sheets.parse(sheet_text(edit))


def test_an_unverified_figure_is_kept_and_shown():
    def mark(data):
        first_family(data)["sources"]["network"].update(verified=False, reason="page not reachable")
    parsed = price_sheets.parse(sheet_text(mark))
    sheet = parsed.families[0]
    assert sheet.unverified == {"network": "page not reachable"}
    assert sheet.describe().endswith("; unverified: network")


def test_the_price_sheet_file_is_not_offered_as_a_scenario_preset():
    assert "price_sheets" not in preset_names()
