"""Hypothesis strategies the tests draw scenarios from."""

from __future__ import annotations

import copy
import json
import math

from hypothesis import strategies as st

from scaling_plane import load_preset

PAPER = load_preset("paper")
PAPER_DATA = json.loads(PAPER.to_json())


# ----------------------------------------------------------------- hostile values
NUMBERS = st.sampled_from([0, -1, 0.0, -0.0, 1, 1e308, -1e308, 5e-324, 1e13, 1e12, 10**30, -(10**30),
                           math.nan, math.inf, -math.inf, 0.5, 2**63])
TEXT = st.one_of(st.text(max_size=40), st.sampled_from(
    ["", " ", "é" * 10_000, "\x00", "<script>alert(1)</script>", "🙂" * 300, "\u202e", "medium", "large", "paper"]))
LEAVES = st.one_of(st.none(), st.booleans(), NUMBERS, st.floats(), st.integers(), TEXT)
HOSTILE = st.one_of(
    LEAVES,
    st.lists(LEAVES, max_size=6),
    st.dictionaries(st.text(max_size=6), LEAVES, max_size=3),
    st.sampled_from([[], {}, [[]], [{}], [1.0] * 1_000_000, list(range(1, 20_000)),
                     [dict(PAPER_DATA["tiers"][0], name=f"t{i}") for i in range(10_000)]]),
)


def paths(data, prefix=()):
    """Every place in a JSON document: object keys and the first few list items."""
    yield prefix
    if isinstance(data, dict):
        for key, value in data.items():
            yield from paths(value, (*prefix, key))
    elif isinstance(data, list):
        for i, value in enumerate(data[:3]):
            yield from paths(value, (*prefix, i))


PATHS = [p for p in paths(PAPER_DATA) if p]


@st.composite
def mutated_scenarios(draw) -> str:
    data = json.loads(json.dumps(PAPER_DATA))
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        parent = data
        try:
            for part in path[:-1]:
                parent = parent[part]
            op = draw(st.sampled_from(["set", "set", "set", "delete", "extra"]))
            if op == "set":
                # a copy: sampled_from hands out the same list or dict each time, and a later
                # mutation inside it could then put it inside itself
                parent[path[-1]] = copy.deepcopy(draw(HOSTILE))
            elif op == "delete" and isinstance(parent, dict):
                del parent[path[-1]]
            elif isinstance(parent, dict):
                parent[draw(st.text(min_size=1, max_size=10))] = draw(LEAVES)
        except (KeyError, IndexError, TypeError):
            pass  # an earlier mutation removed or replaced this path
    return json.dumps(data, allow_nan=True)  # NaN and Infinity as the JSON extension Python reads
