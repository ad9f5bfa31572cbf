"""Workload traces: generators with their parameters, and import from CSV.

Every generator is a small frozen model (its fields are the parameters, their
docstrings the help text) and `generate` turns one into intensities, the same ones
for the same parameters and seed. `read_trace_csv` turns a file of request rates
(one column, or a timestamp and counts) into a trace, resampled and scaled as asked,
and refuses a bad file with a message naming the problem and the line.
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from ._base import MAX_MAGNITUDE, _Model

MAX_STEPS = 100_000
"""The longest trace a scenario may hold (generated, imported or typed in)."""
MAX_BYTES = 5 * 2**20
"""The largest trace file read (the dashboard's upload limit too)."""


class TraceError(ValueError):
    """A trace that cannot be made or read, with a one-line message for people."""


# ---------------------------------------------------------------------------- generators
class Phases(_Model):
    """The paper's kind of trace: constant levels held for a number of steps each."""

    kind: Literal["phases"] = "phases"
    levels: tuple[float, ...] = Field((60.0, 100.0, 160.0, 100.0, 60.0), min_length=1)
    """Intensity of each phase, in order (>= 0)."""
    lengths: tuple[int, ...] = Field((10, 10, 10, 10, 10), min_length=1)
    """Steps in each phase (>= 0), one per level."""

    @model_validator(mode="after")
    def _pairs(self) -> Phases:
        if len(self.levels) != len(self.lengths):
            raise ValueError(f"phases need one length per level ({len(self.levels)} levels, {len(self.lengths)} lengths)")
        if any(v < 0 for v in self.levels) or any(n < 0 for n in self.lengths):
            raise ValueError("phase levels and lengths must be >= 0")
        return self


class Diurnal(_Model):
    """A daily swing: mean + amplitude x sin(2 pi t / period), plus seeded noise."""

    kind: Literal["diurnal"] = "diurnal"
    steps: int = Field(192, ge=1, le=MAX_STEPS)
    """Length of the trace."""
    mean: float = Field(100.0, ge=0)
    """Average intensity."""
    amplitude: float = Field(50.0, ge=0)
    """Height of the swing above and below the mean."""
    period: float = Field(96.0, gt=0)
    """Steps per cycle (96 = one day of 15-minute steps)."""
    noise: float = Field(0.0, ge=0)
    """Standard deviation of Gaussian noise added to each step."""
    seed: int = Field(0, ge=0)
    """Seed of the noise: the same seed gives the same trace."""


class Spike(_Model):
    """A flash crowd: a base level with one spike that rises, holds and falls back."""

    kind: Literal["spike"] = "spike"
    steps: int = Field(60, ge=1, le=MAX_STEPS)
    """Length of the trace."""
    base: float = Field(60.0, ge=0)
    """Intensity outside the spike."""
    peak: float = Field(240.0, ge=0)
    """Intensity at the top of the spike."""
    start: int = Field(20, ge=0)
    """Step at which the spike starts to rise."""
    duration: int = Field(6, ge=0)
    """Steps the spike holds its peak."""
    ramp: int = Field(2, ge=0)
    """Steps to rise to the peak, and again to fall back (0 = a jump)."""


class Ramp(_Model):
    """A straight line from one intensity to another."""

    kind: Literal["ramp"] = "ramp"
    steps: int = Field(50, ge=1, le=MAX_STEPS)
    """Length of the trace."""
    start: float = Field(20.0, ge=0)
    """Intensity at the first step."""
    end: float = Field(200.0, ge=0)
    """Intensity at the last step."""


class RandomWalk(_Model):
    """A seeded random walk, kept within [floor, ceiling]."""

    kind: Literal["random_walk"] = "random_walk"
    steps: int = Field(100, ge=1, le=MAX_STEPS)
    """Length of the trace."""
    start: float = Field(100.0, ge=0)
    """Intensity at the first step."""
    step_sd: float = Field(8.0, ge=0)
    """Standard deviation of each step's change."""
    floor: float = Field(0.0, ge=0)
    """Lowest intensity the walk may reach."""
    ceiling: float = Field(400.0, ge=0)
    """Highest intensity the walk may reach."""
    seed: int = Field(0, ge=0)
    """Seed of the walk: the same seed gives the same trace."""

    @model_validator(mode="after")
    def _bounds(self) -> RandomWalk:
        if self.ceiling < self.floor:
            raise ValueError(f"ceiling ({self.ceiling:g}) must be >= floor ({self.floor:g})")
        return self


class StepChange(_Model):
    """A test pattern: one level, then a sudden change to another that stays."""

    kind: Literal["step_change"] = "step_change"
    steps: int = Field(50, ge=1, le=MAX_STEPS)
    """Length of the trace."""
    before: float = Field(60.0, ge=0)
    """Intensity before the change."""
    after: float = Field(160.0, ge=0)
    """Intensity from the change on."""
    at: int = Field(25, ge=0)
    """Step of the change."""


TraceSpec = Annotated[Phases | Diurnal | Spike | Ramp | RandomWalk | StepChange, Field(discriminator="kind")]
GENERATORS: dict[str, type[_Model]] = {
    m.model_fields["kind"].default: m for m in (Phases, Diurnal, Spike, Ramp, RandomWalk, StepChange)
}
GENERATOR_LABELS = {"phases": "Phases", "diurnal": "Diurnal", "spike": "Spike (flash crowd)", "ramp": "Ramp",
                    "random_walk": "Random walk", "step_change": "Step change"}


def generate(spec) -> tuple[float, ...]:
    """The intensities a generator describes (non-negative; the same every time)."""
    if isinstance(spec, Phases):
        if sum(spec.lengths) > MAX_STEPS:
            raise TraceError(f"the phases add up to {sum(spec.lengths):,} steps; at most {MAX_STEPS:,} are allowed")
        x = np.repeat(np.asarray(spec.levels, dtype=float), spec.lengths)
        if x.size == 0:
            raise TraceError("the phases add up to no steps: give a phase at least one step")
    elif isinstance(spec, Diurnal):
        t = np.arange(spec.steps)
        x = spec.mean + spec.amplitude * np.sin(2 * np.pi * t / spec.period)
        x = x + np.random.default_rng(spec.seed).normal(0.0, spec.noise, spec.steps) if spec.noise else x
    elif isinstance(spec, Spike):
        t = np.arange(spec.steps, dtype=float)
        top_from, top_to = spec.start + spec.ramp, spec.start + spec.ramp + spec.duration
        rise = np.clip((t - spec.start + 1) / (spec.ramp + 1), 0, 1)
        fall = np.clip((top_to + spec.ramp - t) / (spec.ramp + 1), 0, 1)
        share = np.where(t < top_from, rise, np.where(t < top_to, 1.0, fall))
        x = spec.base + (spec.peak - spec.base) * share
    elif isinstance(spec, Ramp):
        x = np.linspace(spec.start, spec.end, spec.steps)
    elif isinstance(spec, RandomWalk):
        moves = np.random.default_rng(spec.seed).normal(0.0, spec.step_sd, spec.steps)
        moves[0] = 0.0
        x = np.empty(spec.steps)
        level = min(max(spec.start, spec.floor), spec.ceiling)
        for i, move in enumerate(moves.tolist()):  # clamped at each step, so the walk slides along a bound
            level = min(max(level + move, spec.floor), spec.ceiling)
            x[i] = level
    elif isinstance(spec, StepChange):
        x = np.where(np.arange(spec.steps) < spec.at, spec.before, spec.after).astype(float)
    else:
        raise TraceError(f"unknown trace generator {type(spec).__name__}")
    return tuple(float(v) for v in np.round(np.clip(x, 0.0, None), 6))


def describe(spec) -> str:
    """One line naming the generator and its parameters."""
    params = ", ".join(f"{k}={_short(v)}" for k, v in spec.model_dump().items() if k != "kind")
    return f"{GENERATOR_LABELS[spec.kind]}: {params}"


def _short(v) -> str:
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_short(i) for i in v) + "]"
    return f"{v:g}" if isinstance(v, float) else str(v)


# ---------------------------------------------------------------------------- CSV import
@dataclass(frozen=True)
class ImportedTrace:
    """A trace read from a file, with what was done to it."""

    intensities: tuple[float, ...]
    source: str  # the file's name
    sha256: str
    column: str
    rows: int  # data rows read
    filled: int  # empty cells filled in by linear interpolation
    steps: int | None  # resampled to this many steps, if asked
    scale: tuple[float, float] | None  # mapped onto this intensity range, if asked

    def describe(self) -> str:
        parts = [f"column {self.column!r}", f"{self.rows:,} rows"]
        if self.filled:
            parts.append(f"{self.filled} empty values filled by interpolation")
        if self.steps:
            parts.append(f"resampled to {self.steps:,} steps")
        if self.scale:
            parts.append(f"scaled to {self.scale[0]:g}..{self.scale[1]:g}")
        return ", ".join(parts)


@dataclass(frozen=True)
class _Table:
    header: list[str]
    rows: list[tuple[int, list[str]]]  # (line number in the file, cells)
    numeric: list[str]  # columns whose filled cells all parse as numbers


def _number(cell: str) -> float | None:
    try:
        return float(cell)
    except ValueError:
        return None


def _read_table(data: bytes | str, source: str) -> _Table:
    raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    if len(raw) > MAX_BYTES:
        raise TraceError(f"{source} is {len(raw) / 2**20:.1f} MiB; trace files may be at most {MAX_BYTES // 2**20} MiB")
    if b"\x00" in raw:
        raise TraceError(f"{source} is not a text file (it contains NUL bytes)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise TraceError(f"{source} is not UTF-8 text (byte {exc.start} cannot be read)") from None
    reader = csv.reader(io.StringIO(text, newline=""))  # newline="": csv itself reads \r, \n and \r\n
    try:
        lines = [(n, row) for n, row in enumerate(reader, start=1) if any(c.strip() for c in row)]
    except csv.Error as exc:
        raise TraceError(f"{source} line {reader.line_num}: not readable as CSV ({exc})") from None
    if not lines:
        raise TraceError(f"{source} is empty")
    first = [c.strip() for c in lines[0][1]]
    has_header = any(c and _number(c) is None for c in first)
    header = first if has_header else (["value"] if len(first) == 1 else [f"column {i + 1}" for i in range(len(first))])
    body = lines[1:] if has_header else lines
    if not body:
        raise TraceError(f"{source} has a header but no data rows")
    width = len(header)
    for n, row in body:
        if len(row) != width:
            raise TraceError(f"{source} line {n}: {len(row)} fields where the header has {width}")
    numeric = [name for k, name in enumerate(header)
               if any(row[k].strip() for _, row in body)
               and all(_number(row[k]) is not None for _, row in body if row[k].strip())]
    return _Table(header, [(n, [c.strip() for c in row]) for n, row in body], numeric)


def _names(header: list[str], most: int = 10) -> str:
    """Column names for a message: quoted (a name may hold a comma or a newline), cut short."""
    shown = ", ".join(repr(h[:40]) for h in header[:most])
    return shown + (f" and {len(header) - most} more" if len(header) > most else "")


class TooManyRows(TraceError):
    """A file with more data rows than a trace may hold, read without a step count to resample it to."""

    def __init__(self, source: str, rows: int, advice: str = f"resample it to at most {MAX_STEPS:,} steps"):
        self.source, self.rows = source, rows
        super().__init__(f"{source} has {rows:,} rows, more than the {MAX_STEPS:,} steps a trace may hold; {advice}")


def trace_columns(data: bytes | str, source: str = "trace.csv") -> list[str]:
    """The columns of a trace file that hold numbers, in file order (the first is the default)."""
    return _read_table(data, source).numeric


def trace_layout(data: bytes | str, source: str = "trace.csv") -> tuple[list[str], int]:
    """The numeric columns of a trace file (the first is the default) and its number of data rows."""
    table = _read_table(data, source)
    return table.numeric, len(table.rows)


def read_trace_csv(
    data: bytes | str,
    source: str = "trace.csv",
    column: str | None = None,
    steps: int | None = None,
    scale: tuple[float, float] | None = None,
) -> ImportedTrace:
    """A trace from CSV: one column of request rates, or a timestamp and one or more counts.

    `column` picks the column (by default the first numeric one); empty cells (a gap,
    an outage) are filled by linear interpolation; `steps` resamples (bin means when
    shrinking, linear interpolation when stretching); `scale` = (low, high) maps the
    trace's minimum and maximum onto that intensity range.
    """
    table = _read_table(data, source)
    column = _pick_column(table, column, source)
    values = _column_values(table, column, source)
    gaps = np.isnan(values)
    values = _shaped(_filled(values, gaps, column, source), steps, scale, source)
    return ImportedTrace(
        intensities=tuple(float(v) for v in np.round(values, 6)),
        source=source,
        sha256=hashlib.sha256(data.encode("utf-8") if isinstance(data, str) else bytes(data)).hexdigest(),
        column=column,
        rows=len(table.rows),
        filled=int(gaps.sum()),
        steps=steps,
        scale=scale,
    )


def _pick_column(table, column: str | None, source: str) -> str:
    """The column asked for, else the first numeric one."""
    if column is None:
        if not table.numeric:
            raise TraceError(f"{source} has no column of numbers (columns: {_names(table.header)})")
        column = table.numeric[0]
    if column not in table.header:
        raise TraceError(f"{source} has no column {column!r} (columns: {_names(table.header)})")
    return column


def _column_values(table, column: str, source: str) -> np.ndarray:
    """The column's request rates, NaN where a cell is empty; every other cell must be a number >= 0."""
    k = table.header.index(column)
    values = np.empty(len(table.rows))
    for r, (n, row) in enumerate(table.rows):
        cell = row[k]
        if not cell:
            values[r] = np.nan
            continue
        v = _number(cell)
        where = f"{source} line {n}, column {column!r}"
        if v is None:
            raise TraceError(f"{where}: {cell!r} is not a number")
        if not math.isfinite(v):
            raise TraceError(f"{where}: {cell!r} is not a finite number")
        if v < 0:
            raise TraceError(f"{where}: {v:g} is negative; request rates are >= 0")
        if v > MAX_MAGNITUDE:
            raise TraceError(f"{where}: {cell!r} is larger than {MAX_MAGNITUDE:g}, the largest number a scenario takes")
        values[r] = v
    return values


def _filled(values: np.ndarray, gaps: np.ndarray, column: str, source: str) -> np.ndarray:
    """The gaps filled by linear interpolation between their neighbours."""
    if gaps.all():
        raise TraceError(f"{source}: column {column!r} has no values")
    if gaps.any():
        idx = np.arange(values.size)
        values[gaps] = np.interp(idx[gaps], idx[~gaps], values[~gaps])
    return values


def _shaped(values: np.ndarray, steps: int | None, scale: tuple[float, float] | None, source: str) -> np.ndarray:
    """The trace resampled to `steps` and mapped onto the intensity range `scale`, where asked for."""
    if steps is not None:
        if not 1 <= steps <= MAX_STEPS:
            raise TraceError(f"steps must be between 1 and {MAX_STEPS:,} (got {steps})")
        values = resample(values, steps)
    elif values.size > MAX_STEPS:
        raise TooManyRows(source, values.size)
    if scale is not None:
        low, high = scale
        if not (math.isfinite(low) and math.isfinite(high)) or low < 0 or high < low or high > MAX_MAGNITUDE:
            raise TraceError(f"the intensity range must have 0 <= low <= high <= {MAX_MAGNITUDE:g} "
                             f"(got {low:g}..{high:g})")
        values = rescale(values, low, high)
    return values


def resample(values: np.ndarray, steps: int) -> np.ndarray:
    """`steps` values: means over equal bins when shrinking, linear interpolation when stretching."""
    values = np.asarray(values, dtype=float)
    n = values.size
    if steps == n:
        return values.copy()
    if steps < n:
        edges = np.linspace(0, n, steps + 1)
        sums = np.concatenate([[0.0], np.cumsum(values)])
        # bin means with fractional edges: the cumulative sum, interpolated at each edge
        cum = np.interp(edges, np.arange(n + 1), sums)
        return np.diff(cum) / np.diff(edges)
    return np.interp(np.linspace(0, n - 1, steps), np.arange(n), values)


def rescale(values: np.ndarray, low: float, high: float) -> np.ndarray:
    """Map the minimum onto `low` and the maximum onto `high` (a flat trace becomes `low`)."""
    lo, hi = float(values.min()), float(values.max())
    if hi == lo:
        return np.full(values.size, float(low))
    return low + (values - lo) * (high - low) / (hi - lo)
