"""What the CLI prints for people: `simulate`'s table fits the terminal, `sweep` says what it
wrote (on stderr, so a CSV on stdout stays clean); the machine formats are unchanged."""

from __future__ import annotations

import csv
import io
import json

import pytest

from scaling_plane import POLICIES, load_preset, simulate, summary_frame
from scaling_plane.analysis.metrics import REGRET_KEYS, SUMMARY_KEYS
from scaling_plane.cli import format_table, main


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def every_policy():
    scenario = load_preset().updated(policies={**load_preset().policies.model_dump(), "compare": list(POLICIES)})
    return summary_frame(simulate(scenario))


@pytest.mark.parametrize("width", [80, 100, 120, 300])
def test_the_table_of_every_policy_fits_the_terminal_and_holds_every_value(every_policy, width):
    table = format_table(every_policy, "paper", width)
    assert max(len(line) for line in table.splitlines()) <= width
    blocks = table.split("\n\n")
    assert (len(blocks) == 1) == (width == 300)  # a wide terminal takes all twelve side by side
    keys = [k for k in (*SUMMARY_KEYS, *REGRET_KEYS) if k in every_policy]
    seen: dict[str, list[str]] = {}
    for block in blocks:
        lines = block.splitlines()
        body = lines[-len(keys):]
        assert [line.split()[0] for line in body] == keys
        head = " ".join(lines[:-len(keys)])
        for label in every_policy.label:
            if all(word in head.split() for word in label.split()):
                seen.setdefault(label, [])
        cells = [line.split()[1:] for line in body]
        for column in zip(*cells):
            seen.setdefault("values", []).append(column)
    assert set(seen) - {"values"} == set(every_policy.label)  # each name, wrapped or not
    columns = seen["values"]
    assert len(columns) == len(every_policy)
    for n, column in enumerate(columns):  # the blocks keep the policies' order
        for key, text in zip(keys, column):
            value = every_policy[key].tolist()[n]
            assert text == (f"{value:,}" if isinstance(value, int) else f"{value:,.3f}"), (key, n)


def test_the_terminal_width_is_read_from_the_environment(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "90")
    code, out, _ = run(capsys, "simulate", "--policies", "all")
    assert code == 0 and max(len(line) for line in out.splitlines()) <= 90


def test_machine_formats_are_one_row_per_policy(capsys):
    code, out, _ = run(capsys, "simulate", "--policies", "all", "--format", "csv")
    rows = list(csv.DictReader(io.StringIO(out)))
    assert code == 0 and [r["policy"] for r in rows] == list(POLICIES)
    code, out, _ = run(capsys, "simulate", "--policies", "all", "--format", "json")
    assert [p["policy"] for p in json.loads(out)["policies"]] == list(POLICIES)


def test_sweep_says_what_it_wrote(capsys, tmp_path):
    target = tmp_path / "sweep.csv"
    code, out, err = run(capsys, "sweep", "--x", "sla.max_latency=8:20:3", "--out", str(target))
    assert code == 0 and out == ""
    assert err.strip() == f"sweep: wrote 9 rows (3 points x 3 policies) to {target}"
    assert len(target.read_text().splitlines()) == 10
    code, out, err = run(capsys, "sweep", "--x", "sla.max_latency=8:20:3", "--policies", "diagonal")
    assert code == 0 and err.strip() == "sweep: wrote 3 rows (3 points x 1 policy) to standard output"
    assert out.splitlines()[0].startswith("sla.max_latency,policy,label")  # the CSV alone on stdout
