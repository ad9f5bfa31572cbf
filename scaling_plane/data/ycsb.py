"""The YCSB reader: one measurement from a YCSB run's output, and the node count and tier
a file's name gives."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import PurePath

import numpy as np

from ..model.scenario import MAX_NODES
from .measurements_frame import LATENCY_UNITS, CalibrationError, _check_unit, _text

YCSB_MAX_BYTES = 16 * 1024 * 1024
"""Largest YCSB output file accepted (16 MiB: its per-interval status lines can be long)."""
YCSB_OPERATIONS = ("READ", "UPDATE", "INSERT", "SCAN", "DELETE", "READ-MODIFY-WRITE")
"""The YCSB sections whose latencies make up the mean. READ-MODIFY-WRITE is used only
when neither READ nor UPDATE is reported: YCSB measures a read-modify-write's read and
update again under [READ] and [UPDATE], so counting it too would count them twice."""


_YCSB_LINE = re.compile(r"^\s*\[([A-Za-z0-9_\-]+)\]\s*,\s*([^,]+?)\s*,\s*(.*?)\s*$")
_YCSB_LATENCY = re.compile(r"^(AverageLatency|99thPercentileLatency)\((us|ms)\)$", re.IGNORECASE)


def read_ycsb(text: str | bytes, nodes: int, tier: str, source: str = "ycsb.txt", latency_unit: str = "ms") -> dict:
    """One measurement from a YCSB run's output (the `[SECTION], metric, value` lines).

    throughput: `[OVERALL], Throughput(ops/sec)` (ops per second). latency: the mean of
    the operation sections' `AverageLatency(us)` weighted by their `Operations`
    (see YCSB_OPERATIONS); p99: the same weighted mean of `99thPercentileLatency(us)`
    when every section used reports it (an approximation: the true 99th percentile of
    the mix lies between the smallest and the largest section's), else NaN;
    read_ratio: READ and SCAN operations over all of them. Latencies are converted
    from YCSB's microseconds (or milliseconds, in old versions) to `latency_unit`.
    Every other line (status lines, [CLEANUP], [*-FAILED], garbage collection) is ignored.
    """
    _check_unit(latency_unit)
    _check_configuration(nodes, tier, source)
    values = _ycsb_values(_text(text, source, YCSB_MAX_BYTES, "YCSB output"), source)
    throughput = _ycsb_throughput(values, source)
    latency, p99, read_ratio = _ycsb_latencies(values, source, latency_unit)
    return {
        "nodes": int(nodes), "tier": tier.strip(), "throughput": float(throughput), "latency": latency,
        "p99": p99, "read_ratio": read_ratio, "source": source,
    }


def _check_configuration(nodes, tier, source: str) -> None:
    """The configuration a YCSB file was measured on, as the caller gives it."""
    if isinstance(nodes, bool) or not isinstance(nodes, (int, float, np.integer, np.floating)) or not (
            math.isfinite(nodes) and 0 < nodes <= MAX_NODES and nodes == int(nodes)):
        raise CalibrationError(f"{source}: nodes must be a whole number from 1 to {MAX_NODES:,} (got {nodes!r})")
    if not isinstance(tier, str) or not tier.strip():
        raise CalibrationError(f"{source}: tier must be a tier name (got {tier!r})")


_Values = dict[tuple[str, str], tuple[float, int]]
"""The lines of YCSB output that count, by (section, what): (value, line number)."""


def _ycsb_key(section: str, metric: str) -> tuple[str, str] | None:
    """What a `[SECTION], metric` line gives: ("OVERALL", "throughput"), (section, "operations")
    or (section, "mean_us") and the like; None for a line that does not count."""
    if section == "OVERALL" and metric.lower() == "throughput(ops/sec)":
        return ("OVERALL", "throughput")
    if section in YCSB_OPERATIONS and metric.lower() == "operations":
        return (section, "operations")
    if section in YCSB_OPERATIONS and _YCSB_LATENCY.match(metric):
        kind, unit = _YCSB_LATENCY.match(metric).groups()
        return (section, ("mean" if kind.lower().startswith("average") else "p99") + "_" + unit.lower())
    return None


def _ycsb_values(body: str, source: str) -> _Values:
    """Every line that counts, each once (a second one means two runs in one file)."""
    values: _Values = {}
    for number, line in enumerate(body.splitlines(), start=1):
        match = _YCSB_LINE.match(line)
        if not match:
            continue
        section, metric, raw = match.group(1).upper(), match.group(2).strip(), match.group(3)
        key = _ycsb_key(section, metric)
        if key is None:
            continue
        where = f"{source} line {number}"
        if key in values:
            raise CalibrationError(f"{where}: a second [{section}], {metric} line (first on line "
                                   f"{values[key][1]}); give one YCSB run per file")
        try:
            value = float(raw)
        except ValueError:
            raise CalibrationError(f"{where}: [{section}], {metric} is {raw!r}, not a number") from None
        values[key] = (value, number)
    return values


def _ycsb_throughput(values: _Values, source: str) -> float:
    if ("OVERALL", "throughput") not in values:
        raise CalibrationError(f"{source} has no [OVERALL], Throughput(ops/sec) line; is it the output of a "
                               "YCSB run (the 'run' phase, not only 'load')?")
    throughput, line = values[("OVERALL", "throughput")]
    if not (math.isfinite(throughput) and throughput > 0):
        raise CalibrationError(f"{source} line {line}: [OVERALL] throughput must be a finite number > 0 "
                               f"(got {throughput:g})")
    return throughput


def _latency_of(values: _Values, section: str, kind: str, latency_unit: str) -> tuple[float, int] | None:
    """A section's mean or p99 latency in `latency_unit` and its line, None when not reported."""
    for unit in ("us", "ms"):
        if (section, f"{kind}_{unit}") in values:
            v, n = values[(section, f"{kind}_{unit}")]
            return v * LATENCY_UNITS[unit] / LATENCY_UNITS[latency_unit], n
    return None


def _ycsb_sections(values: _Values, source: str, latency_unit: str) -> list[str]:
    """The operation sections whose latencies make up the mean (see YCSB_OPERATIONS)."""
    present = [s for s in YCSB_OPERATIONS if _latency_of(values, s, "mean", latency_unit) is not None]
    if "READ-MODIFY-WRITE" in present and ("READ" in present or "UPDATE" in present):
        present.remove("READ-MODIFY-WRITE")  # its read and update are already under [READ] and [UPDATE]
    if not present:
        raise CalibrationError(f"{source} has no AverageLatency(us) line for any of "
                               f"{', '.join('[' + s + ']' for s in YCSB_OPERATIONS)}")
    return present


def _ycsb_operations(values: _Values, section: str, source: str, sections: int) -> float:
    """A section's operation count, its weight in the mean; a lone section needs none."""
    ops = values.get((section, "operations"))
    if ops is None:
        if sections > 1:
            raise CalibrationError(f"{source}: [{section}] has an AverageLatency but no Operations line, "
                                   "so it cannot be weighted against the other operations")
        ops = (1.0, 0)
    count, line = ops
    if not (math.isfinite(count) and count >= 0):
        raise CalibrationError(f"{source} line {line}: [{section}] Operations must be a count >= 0 (got {count:g})")
    return count


def _ycsb_latencies(values: _Values, source: str, latency_unit: str) -> tuple[float, float, float]:
    """The mean latency and p99 over the sections weighted by their operations, and the read ratio."""
    present = _ycsb_sections(values, source, latency_unit)
    used, weights, means, p99s = [], [], [], []
    for section in present:
        count = _ycsb_operations(values, section, source, len(present))
        if count == 0:
            continue  # YCSB prints NaN latencies for an operation it never ran
        mean, line = _latency_of(values, section, "mean", latency_unit)
        if not (math.isfinite(mean) and mean > 0):
            raise CalibrationError(f"{source} line {line}: [{section}] AverageLatency must be a finite number > 0")
        p99 = _latency_of(values, section, "p99", latency_unit)
        used.append(section)
        weights.append(count)
        means.append(mean)
        p99s.append(p99[0] if p99 is not None and math.isfinite(p99[0]) else math.nan)
    if not used:
        raise CalibrationError(f"{source}: every operation section reports 0 operations")
    w = np.asarray(weights) / np.sum(weights)
    latency = float(w @ np.asarray(means))
    p99 = float(w @ np.asarray(p99s)) if not np.isnan(p99s).any() else math.nan
    reads = sum(c for s, c in zip(used, weights) if s in ("READ", "SCAN"))
    return latency, p99, float(reads / sum(weights))


def ycsb_name_hint(filename: str, tiers: Sequence[str]) -> tuple[int, str] | None:
    """(nodes, tier) read from a file name, or None when it does not say (or says twice).

    Looks in the file name (its directory ignored) for a node count followed by a
    known tier name, case-insensitively: the number, optionally "node", "nodes" or
    "n", optionally "x", then optionally "_", "-", "." or spaces, then the tier name,
    which must not run on into more letters or digits. ycsb_4_large.txt,
    run-8x_small.log, 16nodes-medium.out and 2xlarge.txt all work. When one tier name
    ends another ("large" and "xlarge"), the longer one wins: 4xlarge.txt reads as
    4 x xlarge (write 4x_large or 4_large for 4 x large).
    """
    stem = PurePath(str(filename).replace("\\", "/")).name
    found: list[tuple[int, str, int, int]] = []
    for name in sorted({t for t in tiers if t}, key=len, reverse=True):
        pattern = (r"(?<![0-9])([0-9]+)\s*(?:nodes?|n)?\s*[x×]?[_\-. ]*(" + re.escape(name) + r")(?![A-Za-z0-9])")
        for m in re.finditer(pattern, stem, flags=re.IGNORECASE):
            found.append((int(m.group(1)), name, m.start(2), m.end(2)))
    # drop a reading whose tier text lies inside a longer tier's (the "large" in "xlarge")
    kept = {(n, t) for n, t, s, e in found
            if not any((s2 <= s and e <= e2 and (e2 - s2) > (e - s)) for _, _, s2, e2 in found)}
    kept = {(n, t) for n, t in kept if n > 0}
    return kept.pop() if len(kept) == 1 else None
