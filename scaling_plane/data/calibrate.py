"""Calibration: fit the surface coefficients to benchmark measurements.

One measurement is one configuration (H nodes of a tier) with its measured
throughput and mean latency (optionally p99 and the workload's read ratio). They
come from a CSV file (`read_measurements_csv`, in `measurements_csv`) or from YCSB's own
output, one file per configuration (`read_ycsb`, in `ycsb`); `measurements_frame` holds
the frame they all return. The readers are re-exported here. `fit` fits

- latency L = a/cpu + b/ram + c/bw + d/(iops/1000) + eta ln H + mu H^theta: linear in
  (a, b, c, d, eta, mu) for a fixed theta, so each theta on a 1-D search (a log-spaced
  grid refined by golden-section search) is a non-negative least squares problem
  (Lawson-Hanson, `nnls`);
- throughput T = H kappa m / (1 + omega ln H) with m = min(cpu, ram, bw, iops/1000):
  H m / T = alpha + beta ln H is a line in ln H, fitted by least squares on relative
  errors with alpha, beta >= 0; kappa = 1 / alpha, omega = beta / alpha.

Exactly collinear columns (two tiers' resources in the same ratio everywhere, so
a and b cannot be told apart) do not stop the fit: NNLS still finds a best fit,
and `Fit.unidentifiable` names the coefficients the measurements do not pin down.
What cannot be fitted at all (too few configurations, a single node count, a tier
the scenario does not know) raises CalibrationError with a one-line message.
`adopt` puts the fitted coefficients into a scenario; figures.calibration_fit draws
measured against modelled. Pure Python: numpy, pandas and pydantic.
docs/calibration.md describes the formats, the method and its limits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..model.scenario import Coefficients, Scenario, Tier
from .measurements_csv import MAX_BYTES, read_measurements_csv  # noqa: F401  (re-exported: the one door)
from .measurements_frame import (  # noqa: F401  (re-exported)
    COLUMNS,
    LATENCY_UNITS,
    CalibrationError,
    measurements_frame,
    synthetic_measurements,
)
from .ycsb import YCSB_MAX_BYTES, YCSB_OPERATIONS, read_ycsb, ycsb_name_hint  # noqa: F401  (re-exported)

LATENCY_PARAMETERS = ("a", "b", "c", "d", "eta", "mu", "theta")
THROUGHPUT_PARAMETERS = ("kappa", "omega")
THETA_RANGE = (0.05, 4.0)
"""Where theta is searched: wide enough for sub-linear (0.3) to super-quadratic (3) growth."""
THETA_GRID = 41
"""Points of the log-spaced theta grid before the golden-section refinement."""


# ----------------------------------------------------------------------------- NNLS


def nnls(A, b, max_iter: int | None = None) -> tuple[np.ndarray, float]:
    """min ||A x - b|| subject to x >= 0 (Lawson and Hanson's active-set method).

    Returns (x, residual norm). Rank-deficient A is fine: each subproblem is solved
    by minimum-norm least squares, and a column whose gradient is only round-off
    (its own subproblem gives it no positive weight) is set aside until the active
    set changes, which stops the classic cycling of the method on collinear columns.

    Long, and it stays whole: it is one algorithm whose steps share its active set, read best
    beside Lawson and Hanson's own description (and to be replaced by scipy's).
    """
    A0 = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float)
    n = A0.shape[1]
    x = np.zeros(n)
    if n == 0 or not np.any(b):
        return x, float(np.linalg.norm(b))
    # Work on columns scaled to a largest entry of 1 (a column of H^4 and one of 1/cpu
    # differ by 1e6), so one tolerance fits every column; zero columns stay out.
    scale = np.max(np.abs(A0), axis=0) if len(A0) else np.zeros(n)
    A = A0 / np.where(scale > 0, scale, 1.0)
    tol = 1e-10 * math.sqrt(len(b)) * np.linalg.norm(b)  # |w_j| <= ||A_j|| ||r|| <= sqrt(m) ||b||
    budget = max_iter or 10 * n + 50
    passive = np.zeros(n, dtype=bool)
    blocked = scale == 0
    w = A.T @ b

    def solve(support: np.ndarray) -> np.ndarray:
        s = np.zeros(n)
        if support.any():
            s[support] = np.linalg.lstsq(A[:, support], b, rcond=None)[0]
        return s

    while budget > 0:
        candidates = ~passive & ~blocked & (w > tol)
        if not candidates.any():
            break
        j = int(np.argmax(np.where(candidates, w, -np.inf)))
        support = passive.copy()
        support[j] = True
        s = solve(support)
        budget -= 1
        if s[j] <= 0:  # w_j > 0 was round-off: j cannot lower the residual
            blocked[j] = True
            continue
        z = x.copy()
        while not (s[support] > 0).all() and budget > 0:
            # move from the feasible z towards s until the first coefficient reaches 0; drop it
            q = support & (s <= 0)
            ratios = z[q] / (z[q] - s[q])
            k = int(np.argmin(ratios))
            z = z + ratios[k] * (s - z)
            z[np.flatnonzero(q)[k]] = 0.0
            support &= z > 0
            z[~support] = 0.0
            s = solve(support)
            budget -= 1
        if not (s[support] > 0).all():  # out of iterations: keep the last feasible point
            s = z
        x, passive = np.where(support, s, 0.0), support
        blocked = scale == 0
        w = A.T @ (b - A @ x)
    x = np.where(scale > 0, x / np.where(scale > 0, scale, 1.0), 0.0)
    return x, float(np.linalg.norm(A0 @ x - b))


# ----------------------------------------------------------------------------- fitting


@dataclass(frozen=True)
class Worst:
    """The point with the largest absolute residual (measured - modelled)."""

    index: int  # row of Fit.points
    label: str  # "4 x large"
    residual: float
    relative: float  # residual / measured

    def __str__(self) -> str:
        return f"{self.label} ({self.residual:+.4g}, {self.relative:+.1%})"


@dataclass(frozen=True, eq=False)
class Fit:
    """Fitted coefficients and how well they reproduce the measurements."""

    coefficients: Coefficients  # fitted a..omega, the scenario's own rho
    points: pd.DataFrame  # one row per measurement, measured against modelled
    r2_latency: float
    r2_throughput: float
    worst_latency: Worst
    worst_throughput: Worst
    theta_searched: tuple[float, float]  # the range of the theta search
    theta_profile: pd.DataFrame  # every theta tried and the latency fit's RMS relative residual there
    standard_errors: Mapping[str, float]  # linearized; NaN where not identifiable or no spare points
    unidentifiable: tuple[str, ...]  # coefficients the measurements do not pin down
    notes: tuple[str, ...]  # anything else worth knowing (theta on the search edge, mixed read ratios)
    tiers: Mapping[str, Tier]  # the specs of the measured tiers the fit used

    def summary(self) -> str:
        """One line: how many points, R^2 and the worst residual of each fit, and any caveat."""
        p = self.points
        text = (f"Fitted {len(p)} measurements ({p['nodes'].nunique()} node counts, {p['tier'].nunique()} tiers): "
                f"latency R^2 {r2_text(self.r2_latency)}, worst {self.worst_latency}; "
                f"throughput R^2 {r2_text(self.r2_throughput)}, worst {self.worst_throughput}")
        if self.unidentifiable:
            text += (f"; not identifiable from these measurements (only a combination is fitted): "
                     f"{', '.join(self.unidentifiable)}")
        if self.notes:
            text += "; " + "; ".join(self.notes)
        return text


def r2_text(r2: float) -> str:
    return "undefined (all measured values equal)" if math.isnan(r2) else f"{r2:.4f}"


def _tier_arrays(scenario: Scenario, frame: pd.DataFrame) -> tuple[dict[str, Tier], np.ndarray]:
    """The measured tiers' specs, and per row (cpu, ram, bw, kiops)."""
    known = {t.name: t for t in scenario.tiers}
    unknown = sorted(set(frame["tier"]) - set(known))
    if unknown:
        raise CalibrationError(f"tier{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))} "
                               f"{'are' if len(unknown) > 1 else 'is'} not in the scenario; its tiers are "
                               f"{', '.join(map(repr, known))}")
    specs = np.array([[known[t].cpu, known[t].ram_gb, known[t].bandwidth_gbps, known[t].iops / 1000.0]
                      for t in frame["tier"]])
    return {t: known[t] for t in dict.fromkeys(frame["tier"])}, specs


def _check_enough(frame: pd.DataFrame, parameters: Sequence[str], what: str) -> None:
    problems = []
    configs = len(set(zip(frame["nodes"], frame["tier"])))
    if configs < len(parameters):
        repeat = f" in {len(frame)} rows" if len(frame) != configs else ""
        problems.append(f"{what} has {len(parameters)} parameters ({', '.join(parameters)}) and needs at least "
                        f"{len(parameters)} distinct measured configurations; got {configs}{repeat}")
    counts = sorted(set(frame["nodes"]))
    if len(counts) < 2 and what == "latency":
        problems.append(f"every measurement is at H = {counts[0]}: eta, mu, theta and omega describe how the "
                        "cluster changes with its node count and need at least two node counts (three or more "
                        "to tell eta, mu and theta apart)")
    elif len(counts) < 2:
        problems.append(f"every measurement is at H = {counts[0]}: omega describes how throughput changes with "
                        "the node count and needs at least two node counts")
    if problems:
        raise CalibrationError("; ".join(problems))


def _latency_columns(specs: np.ndarray, h: np.ndarray, theta: float) -> np.ndarray:
    return np.column_stack([1.0 / specs, np.log(h), h**theta])


def _golden(f, lo: float, hi: float, iterations: int = 60) -> tuple[float, float]:
    """Minimum of f on [lo, hi] by golden-section search: (x, f(x))."""
    g = (math.sqrt(5) - 1) / 2
    c, d = hi - g * (hi - lo), lo + g * (hi - lo)
    fc, fd = f(c), f(d)
    for _ in range(iterations):
        if hi - lo < 1e-12 * max(1.0, abs(hi)):
            break
        if fc <= fd:
            hi, d, fd = d, c, fc
            c = hi - g * (hi - lo)
            fc = f(c)
        else:
            lo, c, fc = c, d, fd
            d = lo + g * (hi - lo)
            fd = f(d)
    return (c, fc) if fc <= fd else (d, fd)


def _unidentifiable(J: np.ndarray, names: Sequence[str]) -> list[str]:
    """Parameters with a component in the null space of the (column-normalized) Jacobian."""
    scale = np.linalg.norm(J, axis=0)
    out = [n for n, s in zip(names, scale) if s == 0]
    live = scale > 0
    if not live.any():
        return out
    Jn = J[:, live] / scale[live]
    _, s, vt = np.linalg.svd(Jn, full_matrices=True)
    rank = int(np.sum(s > 1e-9 * s[0]))
    null = vt[rank:]
    if len(null):
        weight = np.linalg.norm(null, axis=0)
        out += [n for n, w in zip(np.asarray(names)[live], weight) if w > 1e-6]
    return [n for n in names if n in out]


def _standard_errors(J: np.ndarray, residual: np.ndarray, names: Sequence[str], skip: Sequence[str]) -> dict:
    """sqrt(diag(s^2 (J^T J)^+)), s^2 = SSE / (n - p): linearized, ignoring the bounds."""
    n, p = J.shape
    if n <= p:
        return {k: math.nan for k in names}
    s2 = float(residual @ residual) / (n - p)
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    Jn = J / scale
    cov = s2 * np.linalg.pinv(Jn.T @ Jn) / np.outer(scale, scale)
    return {k: (math.nan if k in skip else float(math.sqrt(max(cov[i, i], 0.0)))) for i, k in enumerate(names)}


@dataclass(frozen=True, eq=False)
class PartialFit:
    """One half of a fit: the latency or the throughput coefficients alone."""

    values: Mapping[str, float]  # the fitted coefficients of this half
    modelled: np.ndarray  # the model's value at each measurement
    standard_errors: Mapping[str, float]
    unidentifiable: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    theta_profile: pd.DataFrame | None = None  # latency only


def _search_theta(specs: np.ndarray, h: np.ndarray, y: np.ndarray, lo: float, hi: float,
                  grid: int) -> tuple[float, dict[float, float]]:
    """The theta of the smallest relative residual on [lo, hi] (a log-spaced grid, then a
    golden-section search around its best point), and every theta tried with its residual norm."""
    ones = np.ones_like(y)
    tried: dict[float, float] = {}

    def residual(log_theta: float) -> float:
        theta = math.exp(log_theta)
        if theta not in tried:
            tried[theta] = nnls(_latency_columns(specs, h, theta) / y[:, None], ones)[1]
        return tried[theta]

    logs = np.linspace(math.log(lo), math.log(hi), max(int(grid), 3))
    norms = np.array([residual(v) for v in logs])
    k = int(np.argmin(norms))
    best_log, best = _golden(residual, logs[max(k - 1, 0)], logs[min(k + 1, len(logs) - 1)])
    if norms[k] <= best:
        best_log, best = logs[k], norms[k]
    return math.exp(best_log), tried


def fit_latency(scenario: Scenario, measurements, theta_range: tuple[float, float] = THETA_RANGE,
                grid: int = THETA_GRID) -> PartialFit:
    """The latency half of `fit`: a, b, c, d, eta, mu and theta.

    Least squares on relative residuals (measured - modelled) / measured, so a 2 ms
    and a 40 ms measurement count alike, as they do when the error of a benchmark
    is a share of what it measures.
    """
    frame = measurements_frame(measurements)
    _, specs = _tier_arrays(scenario, frame)
    _check_enough(frame, LATENCY_PARAMETERS, "latency")
    lo, hi = (float(v) for v in theta_range)
    if not (0 < lo < hi and math.isfinite(hi)):
        raise CalibrationError(f"the theta search range must satisfy 0 < low < high (got {theta_range})")
    h = frame["nodes"].to_numpy(dtype=float)
    y = frame["latency"].to_numpy(dtype=float)
    theta, tried = _search_theta(specs, h, y, lo, hi, grid)
    x, _ = nnls(_latency_columns(specs, h, theta) / y[:, None], np.ones_like(y))
    if x[5] * np.max(h**theta) <= 1e-9 * np.max(y):  # an H^theta term lost in round-off is none
        x[5] = 0.0
    values = dict(zip(LATENCY_PARAMETERS[:6], map(float, x)))
    notes = []
    if values["mu"] == 0:
        theta = scenario.coefficients.theta
        notes.append(f"mu = 0, so theta has no effect and keeps the scenario's {theta:g}")
    elif math.isclose(theta, lo, rel_tol=1e-6) or math.isclose(theta, hi, rel_tol=1e-6):
        notes.append(f"theta = {theta:.3g} is at the edge of the search range [{lo:g}, {hi:g}]")
    values["theta"] = float(theta)
    X = _latency_columns(specs, h, theta)
    modelled = X @ x
    J = np.column_stack([X, values["mu"] * h**theta * np.log(h)]) / y[:, None]  # d(relative residual)
    unidentifiable = _unidentifiable(J, LATENCY_PARAMETERS)
    errors = _standard_errors(J, (y - modelled) / y, LATENCY_PARAMETERS, unidentifiable)
    profile = pd.DataFrame({"theta": sorted(tried)})
    profile["rms_relative_residual"] = [tried[t] / math.sqrt(len(y)) for t in profile["theta"]]
    return PartialFit(values, modelled, errors, tuple(unidentifiable), tuple(notes), profile)


def _bottleneck(specs: np.ndarray) -> np.ndarray:
    return specs.min(axis=1)  # min(cpu, ram, bw, iops / 1000), as in Plane


def fit_throughput(scenario: Scenario, measurements) -> PartialFit:
    """The throughput half of `fit`: kappa and omega from the line H m / T = alpha + beta ln H.
    Latency is not used, so the measurements may leave it empty."""
    frame = measurements_frame(measurements, require_latency=False)
    _, specs = _tier_arrays(scenario, frame)
    _check_enough(frame, THROUGHPUT_PARAMETERS, "throughput")
    h = frame["nodes"].to_numpy(dtype=float)
    t = frame["throughput"].to_numpy(dtype=float)
    m = _bottleneck(specs)
    line = h * m / t  # = alpha + beta ln H
    # Each row divided by its own value: least squares on relative errors, which are
    # (to first order) the relative errors of T, so a 1000 ops/s point counts as much
    # as a 100,000 ops/s one.
    U = np.column_stack([np.ones_like(h), np.log(h)]) / line[:, None]
    (alpha, beta), _ = nnls(U, np.ones_like(h))
    if not alpha > 1e-12 * float(np.max(line)):
        raise CalibrationError(
            "throughput cannot be fitted: per-node throughput falls with the node count faster than "
            "1 / (1 + omega ln H) allows (the line H x min(cpu, ram, bw, iops/1000) / T = 1/kappa + "
            "(omega/kappa) ln H reaches 0 at H = 1); check the throughput column and the tier specs")
    kappa, omega = 1.0 / alpha, beta / alpha
    modelled = h * kappa * m / (1.0 + omega * np.log(h))
    r = np.ones_like(h) - U @ np.array([alpha, beta])
    n = len(h)
    errors = {"kappa": math.nan, "omega": math.nan}
    if n > 2:
        cov = float(r @ r) / (n - 2) * np.linalg.pinv(U.T @ U)
        grad_k = np.array([-1.0 / alpha**2, 0.0])  # kappa = 1 / alpha
        grad_o = np.array([-beta / alpha**2, 1.0 / alpha])  # omega = beta / alpha
        errors = {"kappa": float(math.sqrt(max(grad_k @ cov @ grad_k, 0.0))),
                  "omega": float(math.sqrt(max(grad_o @ cov @ grad_o, 0.0)))}
    return PartialFit({"kappa": float(kappa), "omega": float(omega)}, modelled, errors)


def _r2(measured: np.ndarray, modelled: np.ndarray) -> float:
    total = float(np.sum((measured - measured.mean()) ** 2))
    if total == 0:
        return math.nan
    return 1.0 - float(np.sum((measured - modelled) ** 2)) / total


def _worst(points: pd.DataFrame, what: str) -> Worst:
    i = int(np.argmax(np.abs(points[f"{what}_residual"].to_numpy())))
    row = points.iloc[i]
    return Worst(i, str(row["label"]), float(row[f"{what}_residual"]), float(row[f"{what}_relative"]))


def fit(scenario: Scenario, measurements, *, theta_range: tuple[float, float] = THETA_RANGE,
        grid: int = THETA_GRID) -> Fit:
    """Fit a, b, c, d, eta, mu, theta (latency) and kappa, omega (throughput) to measurements.

    `measurements` is a frame from `read_measurements_csv`, or anything
    `measurements_frame` takes (such as a list of `read_ycsb` results). Tier specs
    come from the scenario by name. Raises CalibrationError for what cannot be fitted.
    """
    frame = measurements_frame(measurements)
    tiers, _ = _tier_arrays(scenario, frame)
    _check_enough(frame, LATENCY_PARAMETERS, "latency")
    lat = fit_latency(scenario, frame, theta_range, grid)
    thr = fit_throughput(scenario, frame)
    coefficients = Coefficients(**lat.values, **thr.values, rho=scenario.coefficients.rho)

    points = frame[["nodes", "tier"]].copy()
    points.insert(2, "label", [f"{n} x {t}" for n, t in zip(frame["nodes"], frame["tier"])])
    for what, modelled in (("latency", lat.modelled), ("throughput", thr.modelled)):
        measured = frame[what].to_numpy(dtype=float)
        points[f"{what}_measured"] = measured
        points[f"{what}_modelled"] = modelled
        points[f"{what}_residual"] = measured - modelled
        points[f"{what}_relative"] = (measured - modelled) / measured
    for col in ("p99", "read_ratio", "source"):
        points[col] = frame[col].to_numpy()

    notes = list(lat.notes)
    ratios = frame["read_ratio"].dropna()
    if len(ratios) and ratios.max() - ratios.min() > 0.05:
        notes.append(f"read ratios range from {ratios.min():.2f} to {ratios.max():.2f}, which the static model "
                     "does not account for")
    if frame["nodes"].nunique() == 2 and "theta" not in lat.unidentifiable:
        notes.append("only two node counts: measure at three or more to trust eta, mu and theta")
    return Fit(
        coefficients=coefficients,
        points=points,
        r2_latency=_r2(points["latency_measured"].to_numpy(), lat.modelled),
        r2_throughput=_r2(points["throughput_measured"].to_numpy(), thr.modelled),
        worst_latency=_worst(points, "latency"),
        worst_throughput=_worst(points, "throughput"),
        theta_searched=(float(theta_range[0]), float(theta_range[1])),
        theta_profile=lat.theta_profile,
        standard_errors={**lat.standard_errors, **thr.standard_errors},
        unidentifiable=tuple(lat.unidentifiable),
        notes=tuple(notes),
        tiers=tiers,
    )


def adopt(scenario: Scenario, fit: Fit) -> Scenario:
    """The scenario with the fitted coefficients (a validated copy; rho and everything else kept).

    Refuses when a measured tier's specs have changed since the fit: coefficients
    fitted to one set of specs mean nothing for another.
    """
    known = {t.name: t for t in scenario.tiers}
    for name, spec in fit.tiers.items():
        if name not in known:
            raise CalibrationError(f"the fit used tier {name!r}, which this scenario no longer has; fit again")
        if known[name] != spec:
            raise CalibrationError(f"tier {name!r} has changed since the fit; fit again with the current specs")
    fitted = fit.coefficients.model_dump()
    fitted["rho"] = scenario.coefficients.rho
    return scenario.updated(coefficients=fitted)
