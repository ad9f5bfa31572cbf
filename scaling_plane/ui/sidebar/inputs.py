"""What every section's controls share: the form they draw into, help texts, bounded number inputs."""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import field as dataclass_field
from typing import Any

from pydantic import ValidationError

from ...model.scenario import Scenario, Source
from .. import state


def _help(model, field: str) -> str:
    return model.model_fields[field].description or ""


@dataclass
class _Form:
    """What every section reads: the scenario it starts from, the widget keys of this edit generation,
    and the parts drawn so far (the control section offers the node counts and tiers typed above it)."""

    s: Any
    base: Scenario
    parts: dict = dataclass_field(default_factory=dict)
    trace_source: Source | None = None

    def k(self, name: str) -> str:
        return f"{name}@{self.s[state.GEN]}"


def _valid(model, values: dict) -> bool:
    try:
        model.model_validate(values)
    except ValidationError:
        return False
    return True


def _setting_input(col, model, name: str, value, key: str):
    """A number input bounded by the field's constraints (strict bounds are left to validation)."""
    field = model.model_fields[name]
    lo = hi = None
    for rule in field.metadata:
        lo = getattr(rule, "ge", getattr(rule, "gt", lo))
        hi = getattr(rule, "le", getattr(rule, "lt", hi))
    label = name.removesuffix("_minutes").replace("_", " ").capitalize()  # times: the caption names the unit
    if field.annotation is int:
        return col.number_input(label, min_value=lo, max_value=hi, value=int(value), step=1, key=key,
                                help=_help(model, name))
    step = 0.01 if hi is not None and hi <= 1 else (1.0 if value < 1000 else 60.0)
    return col.number_input(label, min_value=None if lo is None else float(lo), max_value=None if hi is None else float(hi),
                            value=float(value), step=step, format="%g", key=key, help=_help(model, name))


def _step(value: float) -> float:
    if value <= 0:
        return 0.1
    return float(10 ** math.floor(math.log10(value)) / 10)
