"""Plotly figure builders: results in, a figure out; no I/O and no UI.

Each figure function builds its figure as plain data (a dict plotly.js reads as it is) and
is wrapped by `figure_function`: calling it returns a validated `go.Figure` (for export,
notebooks and tests), and its `.spec(...)` returns the dict itself, which the dashboard
hands to the browser without plotly's object validation. One implementation per figure.

Every figure takes ``style`` (``web``, ``slides``, ``paper``, ``paper-wide``; see
`theme`), which sets its size, type, line widths and marker sizes, and uses one colour,
dash and marker per policy (`theme.POLICY_STYLES`).
"""

from __future__ import annotations

import functools
import html
from collections.abc import Mapping

import numpy as np
import plotly.graph_objects as go

from ..analysis.simulate import PolicyRun
from ..data.calibrate import r2_text
from ..model.surfaces import Plane
from . import theme
from .theme import (  # noqa: F401  (STYLES, STYLE_NAMES, Style: re-exported by the package)
    LIMIT_COLOR,
    OPTIMUM_COLOR,
    POLICY_STYLES,
    STYLE_NAMES,
    STYLES,
    VIOLATION_COLOR,
    Style,
    StyleLike,
    get_style,
)

POLICY_COLORS = {key: style[0] for key, style in POLICY_STYLES.items()}
POLICY_DASHES = {key: style[1] for key, style in POLICY_STYLES.items()}
POLICY_SYMBOLS = {key: style[2] for key, style in POLICY_STYLES.items()}
LIMIT_LINE = dict(color=LIMIT_COLOR, dash="dashdot", width=1.5)  # SLA limits: neutral, unlike any policy
TEMPLATE = go.layout.Template(theme.template())
LATENCY_UNIT = "model units"


def figure_function(build):
    """`build(...)` returns a figure dict; the wrapped function returns `go.Figure(dict)` and
    keeps `build` as `.spec` for callers that want the plain data."""

    @functools.wraps(build)
    def as_figure(*args, **kwargs) -> go.Figure:
        return go.Figure(build(*args, **kwargs))

    as_figure.spec = build
    return as_figure


def spec_of(fig) -> dict:
    """A figure as plain data: a dict is returned as it is, a go.Figure through to_dict()."""
    return fig if isinstance(fig, dict) else fig.to_dict()


def num(value: float, digits: int = 3) -> str:
    """A number for a person: `digits` significant figures, thousands separated, no exponent
    below a million ("20.4", "1,234", "0.0512")."""
    v = float(value)
    if v != v:
        return "-"
    if abs(v) >= 1000:
        return f"{v:,.0f}"
    return f"{float(f'{v:.{digits}g}'):g}"


# What each surface is called, how to format it, and its colour scale.
METRICS = {
    "cost": ("Cost C (per hour)", ".3g", "Cividis"),
    "latency": (f"Latency L ({LATENCY_UNIT})", ".3g", "Viridis"),
    "throughput": ("Throughput T (ops per interval)", ",.0f", "Viridis"),
    "coordination": ("Coordination cost K", ".3g", "Cividis"),
    "objective": ("Objective F", ".4g", "RdBu_r"),
    "feasibility": ("Feasible under the SLA", "", None),
}
NODES_AXIS = "Node count H"
TIER_AXIS = "Vertical tier V"
STEP_AXIS = "Step"


def _short(title: str) -> str:
    """A metric's name for a colour bar: "Latency L", "Cost C"."""
    return title.split(" (")[0]


def tier_labels(plane: Plane) -> list[str]:
    """Tier names as figure text. Plotly reads a little HTML in labels and hovers (<b>, <a href>),
    and a tier's name is the user's: escaped, it shows as typed."""
    return [html.escape(name) for name in plane.tier_names]


def policy_color(key: str, order: int = 0) -> str:
    return theme.policy_style(key, order)[0]


def _policy_line(key: str, order: int, s: theme.Style, width: float | None = None) -> dict:
    color, dash, _ = theme.policy_style(key, order)
    return dict(color=color, width=width or s.line_width, dash=dash)


def _policy_marker(key: str, order: int, s: theme.Style, size: float | None = None, **extra) -> dict:
    color, _, symbol = theme.policy_style(key, order)
    return dict(symbol=symbol, size=size or s.marker_size, color=color, **extra)


def _layout(style: StyleLike, title: str, subtitle: str = "", legend: list[str] = (), **kw) -> dict:
    return {"template": theme.template(), **theme.frame(style, title, subtitle, legend, **kw)}


def _plane_axes(plane: Plane) -> tuple[dict, dict]:
    x = dict(title=dict(text=TIER_AXIS), type="category", categoryorder="array", categoryarray=tier_labels(plane))
    y = dict(title=dict(text=NODES_AXIS), type="category", categoryorder="array",
             categoryarray=[str(n) for n in plane.scenario.node_counts])
    return x, y


def surface_values(plane: Plane, metric: str, intensity: float) -> np.ndarray:
    """The (nodes x tiers) array of one surface at an intensity."""
    step = plane.at(intensity)
    values = {
        "cost": plane.cost,
        "latency": np.where(step.saturated, np.nan, step.latency),  # saturated cells are labelled, not coloured
        "throughput": plane.throughput,
        "coordination": step.coordination,
        "objective": np.where(step.saturated, np.nan, step.objective),  # its stand-in score would swamp the scale
        "feasibility": step.feasible.astype(float),
    }
    if metric not in values:
        raise ValueError(f"unknown surface {metric!r}; choose one of {', '.join(values)}")
    return values[metric]


def _one_value(z: np.ndarray) -> bool:
    """True when the finite values of z are all equal: a colour bar would then span an
    invented range around that value (negative costs, say) and tell nothing."""
    finite = z[np.isfinite(z)]
    return finite.size > 0 and finite.min() == finite.max()


def _hover(plane: Plane, intensity: float):
    """customdata and hovertemplate giving each cell's breakdown."""
    step = plane.at(intensity)
    why = plane.infeasibility_reason(step)
    status = np.where(step.feasible, "feasible", "infeasible: " + why)
    latency = np.where(step.saturated, "unbounded (saturated)", np.char.mod("%.3f", step.latency))
    custom = np.stack(
        [
            plane.node_latency,
            plane.coordination_latency,
            latency.astype(object),
            plane.throughput,
            plane.cost,
            step.coordination,
            step.objective,
            status.astype(object),
            step.utilization,
        ],
        axis=-1,
    )
    template = (
        "<b>H = %{y} nodes, V = %{x}</b><br>"
        f"L_node = %{{customdata[0]:.3f}}<br>L_coord = %{{customdata[1]:.3f}}<br>"
        f"L = %{{customdata[2]}} {LATENCY_UNIT}<br>T = %{{customdata[3]:,.0f}} (u = %{{customdata[8]:.2f}})<br>"
        "C = %{customdata[4]:.3f}<br>"
        "K = %{customdata[5]:.4f}<br>F = %{customdata[6]:.3f}<br>%{customdata[7]}<extra></extra>"
    )
    return custom, template


def _depends_on_load(plane: Plane, metric: str) -> bool:
    return metric in ("coordination", "objective", "feasibility") or (metric == "latency" and not plane.static_latency)


def _mean_intensity(plane: Plane) -> float:
    return float(np.mean(plane.scenario.workload.intensities))


@figure_function
def heatmap(plane: Plane, metric: str, intensity: float | None = None, mark_optima: bool = False,
            style: StyleLike = "web") -> dict:
    """Heatmap of one surface over the plane, each cell labelled with its value."""
    s = get_style(style)
    x = _mean_intensity(plane) if intensity is None else intensity
    title, fmt, scale = METRICS[metric]
    z = surface_values(plane, metric, x)
    custom, hover = _hover(plane, x)
    tiers = tier_labels(plane)
    nodes = [str(n) for n in plane.scenario.node_counts]
    cells = dict(size=s.font_size)
    if metric == "feasibility":
        text = np.where(z > 0, "feasible", "infeasible").tolist()  # str lists, as in policy_trajectories
        traces = [dict(
            type="heatmap", z=z, x=tiers, y=nodes, text=text, texttemplate="%{text}", zmin=0, zmax=1, textfont=cells,
            colorscale=[[0, "#BBBBBB"], [0.5, "#BBBBBB"], [0.5, "#56B4E9"], [1, "#56B4E9"]],
            showscale=False, customdata=custom, hovertemplate=hover, xgap=2, ygap=2,
        )]
    else:
        traces = [dict(
            type="heatmap", z=z, x=tiers, y=nodes, texttemplate=f"%{{z:{fmt}}}", textfont=cells, colorscale=scale,
            showscale=not _one_value(z), colorbar=theme.colorbar(s, _short(title)),
            customdata=custom, hovertemplate=hover, xgap=2, ygap=2, hoverongaps=True,
        )]
    if metric in ("latency", "objective") and np.isnan(z).any():
        i, j = np.nonzero(np.isnan(z))
        traces.append(dict(type="scatter", x=[tiers[c] for c in j], y=[nodes[r] for r in i], mode="text",
                           text=["saturated"] * len(i), textfont=dict(color=VIOLATION_COLOR, size=s.font_size),
                           hoverinfo="skip", showlegend=False))
    suffix = f" at intensity {num(x)}" if _depends_on_load(plane, metric) else ""
    shapes, legend, note = [], [], ""
    if mark_optima:
        marks, note = _optima_marks(plane, x, s)
        for shape, trace in marks:
            shapes.append(shape)
            traces.append(trace)
            legend.append(trace["name"])
    layout = _layout(s, f"{title}{suffix}", note, legend, colorbar=metric != "feasibility")
    layout["xaxis"], layout["yaxis"] = _plane_axes(plane)
    if shapes:
        layout["shapes"] = shapes
    return dict(data=traces, layout=layout)


def _optima_marks(plane: Plane, intensity: float, s: theme.Style) -> tuple[list[tuple[dict, dict]], str]:
    """Outlines of the cell of lowest F and of the feasible cell of lowest F (they often differ),
    each with an empty trace for its legend entry; and a note when none is feasible."""
    best, feasible = plane.optima(intensity)
    n_tiers = plane.shape[1]
    marks = [(best, "Lowest F ignoring the SLA", "dot", 0.06)]
    if feasible is not None:
        marks.append((feasible, "Lowest F among feasible", "solid", 0.16))
    width = max(2.0, s.line_width * 1.4)
    out = []
    for flat, name, dash, inset in marks:
        i, j = divmod(flat, n_tiers)
        line = dict(color=OPTIMUM_COLOR, width=width, dash=dash)
        out.append((dict(type="rect", x0=j - 0.5 + inset, x1=j + 0.5 - inset, y0=i - 0.5 + inset, y1=i + 0.5 - inset,
                         line=line),
                    dict(type="scatter", x=[None], y=[None], mode="lines", name=f"{name}: {plane.label(flat)}",
                         line=line)))
    return out, ("" if feasible is not None else "no configuration is feasible at this intensity")


def cost_heatmap(plane: Plane, style: StyleLike = "web") -> go.Figure:
    return heatmap(plane, "cost", style=style)


def latency_heatmap(plane: Plane, style: StyleLike = "web") -> go.Figure:
    return heatmap(plane, "latency", style=style)


def objective_heatmap(plane: Plane, intensity: float | None = None, style: StyleLike = "web") -> go.Figure:
    return heatmap(plane, "objective", intensity, mark_optima=True, style=style)


@figure_function
def pick_cell(plane: Plane, intensity: float, current: int, chosen: int | None = None,
              style: StyleLike = "web") -> dict:
    """The feasibility heatmap at an intensity with a click target on every cell (a point whose
    customdata is the cell's flat index), the current configuration ringed and a chosen one marked."""
    fig = heatmap.spec(plane, "feasibility", intensity, style=style)
    tiers, nodes = tier_labels(plane), [str(n) for n in plane.scenario.node_counts]
    i, j = np.divmod(np.arange(plane.nodes.size), plane.shape[1])
    fig["data"].append(dict(
        type="scatter", x=[tiers[c] for c in j], y=[nodes[r] for r in i], mode="markers", name="click a cell",
        showlegend=False, customdata=np.arange(plane.nodes.size),
        marker=dict(size=20, color="rgba(255,255,255,0.12)", line=dict(width=1, color="rgba(0,0,0,0.18)")),
        hovertemplate="%{y} x %{x}<extra>click to choose</extra>",
    ))
    for flat, name, symbol in ((current, "now", "circle-open"), (chosen, "your choice", "x")):
        if flat is not None:
            r, c = divmod(int(flat), plane.shape[1])
            fig["data"].append(dict(type="scatter", x=[tiers[c]], y=[nodes[r]], mode="markers",
                                    name=f"{name}: {plane.label(flat)}", hoverinfo="skip",
                                    marker=dict(size=44, symbol=symbol, color=OPTIMUM_COLOR, line=dict(width=4))))
    fig["layout"].update(clickmode="event+select", dragmode=False)
    return fig


@figure_function
def surface_3d(plane: Plane, metric: str = "latency", intensity: float | None = None, style: StyleLike = "web") -> dict:
    """3D surface of one metric; tiers and node counts sit at even positions."""
    s = get_style(style)
    x = _mean_intensity(plane) if intensity is None else intensity
    title, fmt, scale = METRICS[metric]
    z = surface_values(plane, metric, x)
    custom, hover = _hover(plane, x)
    hover = hover.replace("%{y}", "%{customdata[9]}").replace("%{x}", "%{customdata[10]}")
    n_nodes, n_tiers = plane.shape
    labels = np.stack(
        [np.broadcast_to(np.array([str(n) for n in plane.scenario.node_counts], dtype=object)[:, None], z.shape),
         np.broadcast_to(np.array(tier_labels(plane), dtype=object)[None, :], z.shape)], axis=-1)
    custom = np.concatenate([custom, labels], axis=-1)
    xs, ys = np.arange(n_tiers, dtype=float), np.arange(n_nodes, dtype=float)
    # A surface needs two points along each axis: a single tier or node count is drawn as a
    # strip around its position (a 1 x 1 plane as a flat square), else nothing would show.
    if n_tiers == 1:
        xs, z, custom = np.array([-0.3, 0.3]), np.repeat(z, 2, axis=1), np.repeat(custom, 2, axis=1)
    if n_nodes == 1:
        ys, z, custom = np.array([-0.3, 0.3]), np.repeat(z, 2, axis=0), np.repeat(custom, 2, axis=0)
    drawn = bool(np.isfinite(z).any())
    # One value v everywhere: WebGL's own range around it would show a zero cost among negative
    # ones. Run the axis from 0 to 2v instead (0 to 1 for v = 0), the surface halfway up.
    flat = _one_value(z)
    v = float(np.nanmax(z)) if flat else 0.0
    flat_range = {"range": sorted([0.0, 2 * v]) if v else [0.0, 1.0]} if flat else {}
    bar = {**theme.colorbar(s, _short(title)), "x": SCENE_RIGHT, "xanchor": "left", "len": 0.8}
    # WebGL cannot draw a surface with no finite point (every cell saturated): leave it out and say why
    traces = [dict(type="surface", z=z, x=xs, y=ys, colorscale=scale or "Viridis", customdata=custom,
                   hovertemplate=hover, showscale=not flat, colorbar=bar)] if drawn else []
    suffix = f" at intensity {num(x)}" if _depends_on_load(plane, metric) else ""
    layout = _layout(s, f"{_short(title)} over the Scaling Plane{suffix} (3D)", x_title=False)
    if not drawn:
        layout.update(xaxis=dict(visible=False), yaxis=dict(visible=False),  # no 2-D axes behind the note
                      annotations=[dict(text=theme.wrap(f"every configuration is saturated at intensity {num(x)}: "
                                                        "nothing to draw", theme.layout_width(s) - 20, s.font_size),
                                        xref="paper", yref="paper", x=0.5, y=0.5, showarrow=False)])

    def axis(name: str, ticks: list[str]) -> dict:
        one = {"range": [-0.5, 0.5]} if len(ticks) == 1 else {}  # the strip fills the width of a cell
        # WebGL draws its labels larger than SVG text of the same size: a little smaller here
        return dict(title=dict(text=name, font=dict(size=s.font_size * 0.85)), tickmode="array",
                    tickvals=list(range(len(ticks))), ticktext=ticks, tickfont=dict(size=s.font_size * 0.75), **one)

    layout["margin"].update(l=4, r=4, b=4)
    layout["scene"] = dict(
        # the scene ends where the colour bar begins: no empty band between them
        domain=dict(x=[0, SCENE_RIGHT], y=[0, 1]),
        xaxis=axis(TIER_AXIS, tier_labels(plane)),
        yaxis=axis(NODES_AXIS, [str(n) for n in plane.scenario.node_counts]),
        # the z axis title in the unit-free form: the colour bar carries the unit
        zaxis=dict(title=dict(text=_short(title), font=dict(size=s.font_size * 0.85)), nticks=4,
                   tickfont=dict(size=s.font_size * 0.75), **flat_range),
        aspectmode="manual",
        aspectratio=dict(x=1.25, y=1.25, z=0.75),
        camera=dict(eye=dict(x=1.6, y=-1.6, z=1.0), center=dict(x=0, y=0, z=-0.12)),
    )
    return dict(data=traces, layout=layout)


SCENE_RIGHT = 0.84
"""The 3D scene spans the figure up to here and its colour bar starts here: no empty band between."""


def latency_surface_3d(plane: Plane, style: StyleLike = "web") -> go.Figure:
    return surface_3d(plane, "latency", style=style)


def _offsets(runs: Mapping[str, PolicyRun]) -> dict[str, float]:
    """Small per-policy shifts so paths that share cells stay visible side by side; every
    shifted point stays well inside its cell (cells are drawn, so a reader reads the cell)."""
    n = len(runs)
    step = min(0.1, 0.56 / max(n - 1, 1))  # at most +-0.28 of a cell's +-0.5
    return {k: (i - (n - 1) / 2) * step for i, k in enumerate(runs)}


def _cell_grid(n_tiers: int, n_nodes: int) -> list[dict]:
    """Cell boundaries as thin lines: a point anywhere in a cell reads as that cell's H and V."""
    line = dict(color="#D5DCE6", width=1)
    return ([dict(type="line", xref="x", yref="y", x0=k - 0.5, x1=k - 0.5, y0=-0.5, y1=n_nodes - 0.5, line=line,
                  layer="below") for k in range(n_tiers + 1)]
            + [dict(type="line", xref="x", yref="y", x0=-0.5, x1=n_tiers - 0.5, y0=k - 0.5, y1=k - 0.5, line=line,
                    layer="below") for k in range(n_nodes + 1)])


def _cell_axes(plane: Plane) -> tuple[dict, dict]:
    n_nodes, n_tiers = plane.shape
    x = dict(title=dict(text=TIER_AXIS), tickmode="array", tickvals=list(range(n_tiers)), ticktext=tier_labels(plane),
             range=[-0.5, n_tiers - 0.5], showgrid=False, zeroline=False)
    y = dict(title=dict(text=NODES_AXIS), tickmode="array", tickvals=list(range(n_nodes)),
             ticktext=[str(n) for n in plane.scenario.node_counts], range=[-0.5, n_nodes - 0.5], showgrid=False,
             zeroline=False)
    return x, y


@figure_function
def policy_trajectories(plane: Plane, runs: Mapping[str, PolicyRun], style: StyleLike = "web") -> dict:
    """Each policy's path over the plane, the start and end marked."""
    s = get_style(style)
    n_tiers = plane.shape[1]
    shift = _offsets(runs)
    traces = []
    for order, (key, run) in enumerate(runs.items()):
        states = np.asarray(run.states)
        # one point per stay in a cell (the steps it lasted): the same path, not one point per step
        stay = np.flatnonzero(np.r_[True, states[1:] != states[:-1]])
        last = np.r_[stay[1:] - 1, len(states) - 1]
        i, j = np.divmod(states[stay], n_tiers)
        color = policy_color(key, order)
        st = run.steps
        when = np.where(stay == last, np.char.add("step ", stay.astype(str)),
                        np.char.add(np.char.add(np.char.add("steps ", stay.astype(str)), " to "), last.astype(str)))
        traces.append(dict(
            type="scatter", x=j + shift[key], y=i + shift[key], mode="lines+markers", name=run.label,
            line=_policy_line(key, order, s), marker=_policy_marker(key, order, s),
            # Text goes into a figure as lists of str, never as a numpy string array: the server's JSON
            # encoder (plotly's, through orjson) kept the memory of every numpy string array it encoded,
            # about 7 MiB a 100,000-step draw, and the 1,000-session soak grew without end.
            # tests/test_figures.py checks every figure's spec for them.
            customdata=np.stack([when, st["nodes"].to_numpy()[stay], [html.escape(t) for t in st["tier"].to_numpy()[stay]]],
                                axis=-1).tolist(),
            hovertemplate=f"{run.label}<br>%{{customdata[0]}}: %{{customdata[1]}} x %{{customdata[2]}}<extra></extra>",
            legendgroup=key,
        ))
        for idx, label, symbol in ((0, "start", "circle-open"), (-1, "end", "star")):
            traces.append(dict(
                type="scatter", x=[j[idx] + shift[key]], y=[i[idx] + shift[key]], mode="markers", showlegend=False,
                marker=dict(size=s.marker_size * 1.8, color=color, symbol=symbol, line=dict(width=1.5, color=color)),
                hovertemplate=f"{run.label} {label}: {st['nodes'].iloc[idx]} x {html.escape(st['tier'].iloc[idx])}<extra></extra>",
                legendgroup=key,
            ))
    layout = _layout(s, "Policy trajectories on the Scaling Plane",
                     "open circle: first step; star: last step; each cell is one configuration",
                     [run.label for run in runs.values()])
    layout["xaxis"], layout["yaxis"] = _cell_axes(plane)
    layout["shapes"] = _cell_grid(n_tiers, plane.shape[0])
    return dict(data=traces, layout=layout)


MAX_FRAMES = 400
TRAIL_STEPS = 60


def _animation_steps(plane: Plane) -> np.ndarray:
    n = len(plane.scenario.workload.intensities)
    return np.unique(np.linspace(0, n - 1, min(n, MAX_FRAMES)).round().astype(int))


@figure_function
def animated_trajectories(plane: Plane, runs: Mapping[str, PolicyRun], style: StyleLike = "web",
                          controls: bool = True, step: int | None = None, steps=None) -> dict:
    """Every policy moving over the plane, one client-side frame per step.

    The background shows which configurations are feasible at that step's intensity; each
    policy leaves a trail behind its current position. Playing it needs no server: the
    frames travel with the figure. Long traces are sampled down to MAX_FRAMES frames.

    `controls=False` leaves out the Play/Pause buttons and the step slider (an exported still
    or a video frame); `step` is the step first shown; `steps` limits the frames to those steps.
    """
    s = get_style(style)
    sc = plane.scenario
    n_nodes, n_tiers = plane.shape
    x = np.asarray(sc.workload.intensities, dtype=float)
    shown = _animation_steps(plane) if steps is None else np.asarray(steps, dtype=int)
    first_step = int(shown[0]) if step is None else int(step)
    shift = _offsets(runs)
    positions = {k: np.divmod(r.states, n_tiers) for k, r in runs.items()}
    feasible_at = {}

    def background(t):
        v = x[t]
        if v not in feasible_at:
            feasible_at[v] = plane.at(v).feasible.astype(int)
        return dict(type="heatmap", z=feasible_at[v], x=list(range(n_tiers)), y=list(range(n_nodes)),
                    zmin=0, zmax=1, showscale=False, xgap=3, ygap=3, hoverinfo="skip",
                    colorscale=[[0, "rgba(150,150,150,0.35)"], [1, "rgba(86,180,233,0.35)"]])

    def frame_data(t):
        data = [background(t)]
        # the trail: the last TRAIL_STEPS steps (all of them on short traces), through the
        # shown frames only, so a long trace does not ship its whole history in every frame
        trail = shown[(shown <= t) & (shown > t - TRAIL_STEPS)]
        if not trail.size or trail[-1] != t:
            trail = np.append(trail, t)
        for key in runs:
            i, j = positions[key]
            data.append(dict(type="scatter", x=(j[trail] + shift[key]).tolist(), y=(i[trail] + shift[key]).tolist()))
            data.append(dict(type="scatter", x=[j[t] + shift[key]], y=[i[t] + shift[key]]))
        return data

    first = frame_data(first_step)
    traces = [first[0]]
    for order, (key, run) in enumerate(runs.items()):
        traces.append({**first[1 + 2 * order], "mode": "lines", "name": f"{run.label} trail", "showlegend": False,
                       "line": _policy_line(key, order, s, width=s.line_width * 0.8), "opacity": 0.6,
                       "hoverinfo": "skip", "legendgroup": key})
        traces.append({**first[2 + 2 * order], "mode": "markers", "name": run.label, "legendgroup": key,
                       "marker": _policy_marker(key, order, s, size=s.marker_size * 1.7,
                                                line=dict(width=1.5, color="#FFFFFF")),
                       "hovertemplate": f"{run.label}<extra></extra>"})

    def title(t):
        return f"Step {t}: intensity {num(x[t])}"

    subtitle = "blue cells: feasible at this step's intensity; grey: infeasible"
    legend = [run.label for run in runs.values()]
    # the play controls sit between the plot and the legend, in a band of their own
    controls_h = s.font_size * 4.5 if controls else 0.0
    layout = _layout(s, title(first_step), subtitle, legend, extra_bottom=controls_h)
    layout["title"]["text"] = title(first_step)  # short: never wrapped, so every frame's title fits the same block
    layout["xaxis"], layout["yaxis"] = _cell_axes(plane)
    if controls:
        margin = layout["margin"]
        layout.setdefault("height", round(430 + margin["t"] + margin["b"]))  # web: the figure knows its height
        below = -(theme.axis_band(s) + 6) / max(1.0, layout["height"] - margin["t"] - margin["b"])
        slider_steps = [dict(method="animate", label=str(t), args=[[str(t)], dict(
            mode="immediate", frame=dict(duration=0, redraw=True), transition=dict(duration=0))]) for t in shown]
        layout["updatemenus"] = [dict(
            type="buttons", direction="left", x=0, y=below, xanchor="left", yanchor="top", showactive=False,
            pad=dict(r=10, t=0), font=dict(size=s.font_size),
            buttons=[
                dict(label="Play", method="animate",
                     args=[None, dict(frame=dict(duration=250, redraw=True), transition=dict(duration=0),
                                      fromcurrent=True, mode="immediate")]),
                dict(label="Pause", method="animate",
                     args=[[None], dict(frame=dict(duration=0, redraw=False), transition=dict(duration=0),
                                        mode="immediate")]),
            ],
        )]
        layout["sliders"] = [dict(
            active=int(np.searchsorted(shown, first_step)), x=0.24, y=below, len=0.76, xanchor="left", yanchor="top",
            pad=dict(t=0), font=dict(size=s.font_size), currentvalue=dict(visible=False), steps=slider_steps)]
    frames = [dict(name=str(t), data=frame_data(int(t)), layout=dict(title=dict(text=title(int(t)))))
              for t in shown] if controls else []
    return dict(data=traces, layout=layout, frames=frames)


FADED = 0.45
"""A pinned scenario's (A's) lines: the policy's colour at this opacity, thin and dotted."""


def _line_mode(steps: int) -> str:
    """A line through one point draws nothing: a one-step run gets a marker too."""
    return "lines" if steps > 1 else "lines+markers"


SHORT_TRACE = 10
"""Below this many steps the step axis is ticked at every step (else plotly ticks 0.5, 1.5)."""


def _step_ticks(steps: int) -> dict:
    if steps >= SHORT_TRACE:
        return {}
    return {"dtick": 1, **({"range": [-0.5, 0.5]} if steps == 1 else {})}  # one step: no step -1 or 1


LINE_SPANS = 2000
"""A time series of more steps than this is drawn span by span: the steps split into this many
spans of equal length, each drawn by its lowest and its highest step (in step order) and by the
first step of it that a violation or clipping mark falls on. At a chart's width that is the same
picture as every step (a span is under a pixel), in a fraction of the data the browser and the
server handle: a 100,000-step run's line is 4,000 points, not 100,000."""


def _span_size(steps: int) -> int:
    """Steps per span: 1 (every step drawn) up to LINE_SPANS steps."""
    return 1 if steps <= LINE_SPANS else -(-steps // LINE_SPANS)


def _envelope(y: np.ndarray, k: int) -> np.ndarray:
    """Indices of each span's lowest and highest value (spans of k steps) and of the last step, in order."""
    if k == 1:
        return np.arange(len(y))
    n = len(y)
    rows = -(-n // k)
    low, high = np.full(rows * k, np.inf), np.full(rows * k, -np.inf)  # the padding is never picked
    low[:n] = np.where(np.isnan(y), np.inf, y)
    high[:n] = np.where(np.isnan(y), -np.inf, y)
    start = np.arange(rows) * k
    picks = np.concatenate([start + low.reshape(rows, k).argmin(axis=1), start + high.reshape(rows, k).argmax(axis=1),
                            [0, n - 1]])
    return np.unique(picks[picks < n])


def _first_marked(mask: np.ndarray, k: int) -> np.ndarray:
    """Indices of the first True step of each span of k steps that has one."""
    if k == 1:
        return np.flatnonzero(mask)
    n = len(mask)
    rows = -(-n // k)
    padded = np.zeros(rows * k, dtype=bool)
    padded[:n] = mask
    grid = padded.reshape(rows, k)
    has = grid.any(axis=1)
    return (np.arange(rows) * k + grid.argmax(axis=1))[has]


VIOLATION_MARKS = {
    "latency": ("x", "latency above the limit"),
    "throughput": ("circle-open", "throughput below the buffered demand"),
}
"""How a step that breaks the SLA is marked, by which limit it breaks (both: both marks)."""


def _run_traces(key: str, order: int, run: PolicyRun, column: str, violations: bool, ceiling: float | None,
                name: str, pinned: bool, s: theme.Style) -> tuple[list[dict], bool, set[str]]:
    """One policy's line, its violation marks and its clipped marks, all in one legend group
    (so its legend entry shows and hides them together); whether any value was clipped; and
    which kinds of violation were marked."""
    st = run.steps
    color = policy_color(key, order)
    y = st[column].to_numpy(dtype=float)
    over = y > ceiling if ceiling is not None else np.zeros(len(y), dtype=bool)
    y = np.where(over, ceiling, y) if over.any() else y
    k = _span_size(len(y))
    steps = st["step"].to_numpy()
    drawn = _envelope(y, k)
    group = f"A:{key}" if pinned else key
    faded = {"opacity": FADED} if pinned else {}
    line = dict(color=color, width=s.line_width * 0.8, dash="dot") if pinned else _policy_line(key, order, s)
    one = {} if len(y) > 1 else {"marker": _policy_marker(key, order, s)}
    unit = f" {LATENCY_UNIT}" if column == "latency" else ""
    traces = [dict(
        type="scatter", x=steps[drawn], y=y[drawn], mode=_line_mode(len(y)), name=name,
        line_shape="hv", line=line, legendgroup=group, **faded, **one,
        hovertemplate=f"{name}<br>step %{{x}}: %{{y:.4g}}{unit}<extra></extra>",
    )]
    kinds = set()
    if violations:
        for kind, (symbol, what) in VIOLATION_MARKS.items():
            bad = _first_marked(st[f"{kind}_violation"].to_numpy() & ~over, k)  # a triangle marks those
            if not len(bad):
                continue
            kinds.add(kind)
            traces.append(dict(
                type="scatter", x=steps[bad], y=y[bad], mode="markers",
                name=f"{name}: {kind} violated", legendgroup=group, showlegend=False, **faded,
                marker=dict(symbol=symbol, size=s.marker_size * 1.1, color=color,
                            line=dict(width=max(1.0, s.line_width * 0.6), color=color)),
                hovertemplate=f"{name}<br>step %{{x}}: {what}<extra></extra>",
            ))
    if over.any():
        marked = _first_marked(over, k)
        raw = st[column].to_numpy(dtype=float)[marked]
        what = np.where(st["saturated"].to_numpy()[marked], "saturated (u >= 1): latency unbounded",
                        np.char.add("off the chart: ", np.char.mod("%.4g", raw)))
        traces.append(dict(
            type="scatter", x=steps[marked], y=y[marked], mode="markers", name=f"{name}: clipped",
            marker=dict(symbol="triangle-up", size=s.marker_size * 1.3, color=color, line=dict(width=1, color="#FFFFFF")),
            customdata=what.tolist(), legendgroup=group, showlegend=False, cliponaxis=False, **faded,  # str lists
            hovertemplate=f"{name}<br>step %{{x}}: %{{customdata}}<extra></extra>",
        ))
    return traces, bool(over.any()), kinds


def _limit_line(value: float, label: str, pinned: bool, s: theme.Style) -> tuple[dict, dict]:
    """A horizontal SLA line and its label; A's is faded, dotted and labelled at the right end
    so that it does not sit on B's label when the two limits are close."""
    line = {**LIMIT_LINE, "dash": "dot"} if pinned else LIMIT_LINE
    shape = dict(type="line", xref="x domain", x0=0, x1=1, yref="y", y0=value, y1=value, line=line,
                 **({"opacity": FADED + 0.2} if pinned else {}))
    note = dict(text=label, xref="x domain", x=1 if pinned else 0, xanchor="right" if pinned else "left",
                yref="y", y=value, yanchor="bottom", showarrow=False, font=dict(size=s.font_size))
    return shape, note


def _time_series(
    runs: Mapping[str, PolicyRun], column: str, title: str, y_title: str, violations: bool = True,
    extra: list[dict] = (), limit: tuple[float, str] | None = None, ceiling: float | None = None,
    pinned: Mapping[str, PolicyRun] | None = None, pinned_limit: tuple[float, str] | None = None,
    style: StyleLike = "web",
) -> dict:
    """One line per policy over the steps; `extra` traces are drawn after them and
    `limit` (value, label) is a horizontal SLA line across the plot. Values above
    `ceiling` (a saturated step's infinite latency among them) are drawn at the
    ceiling and marked with a triangle.

    With `pinned` runs (scenario A) their lines are drawn first, behind, faded and dotted in
    each policy's colour and named "A: <label>"; `runs` are then B's, named "B: <label>".
    The two may cover different numbers of steps. `pinned_limit` is A's SLA line.
    """
    s = get_style(style)
    order = {key: n for n, key in enumerate(dict.fromkeys([*runs, *(pinned or {})]))}
    sides = [(pinned, "A: ", True), (runs, "B: ", False)] if pinned is not None else [(runs, "", False)]
    traces, clipped_any, kinds = [], False, set()
    for side, prefix, faded in sides:
        for key, run in side.items():
            drawn, clipped, marked = _run_traces(key, order[key], run, column, violations, ceiling,
                                                 f"{prefix}{run.label}", faded, s)
            traces += drawn
            clipped_any |= clipped
            kinds |= marked
    longest = max((len(run.steps) for side, _, _ in sides for run in side.values()), default=0)
    notes = [f"{'x' if k == 'latency' else 'open circle'}: {VIOLATION_MARKS[k][1]}" for k in VIOLATION_MARKS
             if k in kinds]
    if violations and not kinds:
        notes.append("no step breaks the SLA")
    if clipped_any:
        notes.append(f"a triangle at the top: above {num(ceiling)} or saturated")
    if pinned is not None:
        notes.append("faint dotted lines: A, the pinned scenario (under B's where they agree)")
    if _span_size(longest) > 1:
        notes.append(f"each line drawn through the lowest and highest of every {_span_size(longest):,} steps")
    legend = [t["name"] for t in [*traces, *extra] if t.get("showlegend", True)]
    layout = _layout(s, title, "; ".join(notes), legend)
    yaxis = dict(title=dict(text=y_title))
    if clipped_any:
        yaxis["range"] = [0, ceiling * 1.04]
    layout["xaxis"] = dict(title=dict(text=STEP_AXIS), **_step_ticks(longest))
    layout["yaxis"] = yaxis
    lines = [_limit_line(*limit, pinned=False, s=s)] if limit is not None else []
    if pinned_limit is not None:
        lines.append(_limit_line(*pinned_limit, pinned=True, s=s))
    if lines:
        layout["shapes"] = [shape for shape, _ in lines]
        layout["annotations"] = [note for _, note in lines]
    return dict(data=[*traces, *extra], layout=layout)


LATENCY_CEILING = 3.0
"""Latency plots stop at this many times the SLA limit; anything higher is marked."""


@figure_function
def latency_over_time(runs: Mapping[str, PolicyRun], max_latency: float,
                      pinned: Mapping[str, PolicyRun] | None = None, pinned_max_latency: float | None = None,
                      style: StyleLike = "web") -> dict:
    """Latency per step against the SLA limit; with `pinned` (A's runs) overlaid, A's limit
    is drawn too when it differs from B's."""
    both = pinned is not None and pinned_max_latency is not None and pinned_max_latency != max_latency
    limit = (max_latency, f"{'B: ' if both else ''}max latency {num(max_latency)}")
    pinned_limit = (pinned_max_latency, f"A: max latency {num(pinned_max_latency)}") if both else None
    top = max(max_latency, pinned_max_latency) if both else max_latency
    return _time_series(runs, "latency", "Latency over time", f"Latency L ({LATENCY_UNIT})", limit=limit,
                        ceiling=LATENCY_CEILING * top, pinned=pinned, pinned_limit=pinned_limit, style=style)


def _demand(runs: Mapping[str, PolicyRun], buffer: float, prefix: str = "", pinned: bool = False,
            s: theme.Style | None = None) -> list[dict]:
    """The required throughput per step and the buffered line a policy must reach."""
    first = next(iter(runs.values())).steps
    step, required = first["step"].to_numpy(), first["required_throughput"].to_numpy()
    drawn = _envelope(required, _span_size(len(required)))  # the buffered line is a multiple: the same steps
    step, required = step[drawn], required[drawn]
    faded = {"opacity": FADED} if pinned else {}
    return [
        dict(type="scatter", x=step, y=required, name=f"{prefix}required", line_shape="hv", **faded,
             line=dict(color="#999999", width=1.5, **({"dash": "dot"} if pinned else {})),
             hovertemplate=f"step %{{x}}: {prefix}required %{{y:,.0f}}<extra></extra>"),
        dict(type="scatter", x=step, y=required * buffer, line_shape="hv", **faded,
             name=f"{prefix}required x buffer {buffer:g}", line={**LIMIT_LINE, **({"dash": "dot"} if pinned else {})},
             hovertemplate=f"step %{{x}}: {prefix}needed %{{y:,.0f}}<extra></extra>"),
    ]


@figure_function
def throughput_over_time(runs: Mapping[str, PolicyRun], throughput_buffer: float,
                         pinned: Mapping[str, PolicyRun] | None = None, pinned_buffer: float | None = None,
                         style: StyleLike = "web") -> dict:
    """Each policy's throughput against the demand; with `pinned` (A's runs) overlaid, A's
    demand is drawn too when its trace, demand per intensity or buffer differ from B's."""
    demand = _demand(runs, throughput_buffer)
    if pinned is not None:
        a_buffer = throughput_buffer if pinned_buffer is None else pinned_buffer
        a_demand = _demand(pinned, a_buffer, "A: ", pinned=True)
        same = a_buffer == throughput_buffer and np.array_equal(a_demand[0]["y"], demand[0]["y"])
        if not same:
            demand = [*a_demand, *_demand(runs, throughput_buffer, "B: ")]
    return _time_series(runs, "throughput", "Throughput against demand", "Throughput (ops per interval)",
                        extra=demand, pinned=pinned, style=style)


@figure_function
def cost_over_time(runs: Mapping[str, PolicyRun], pinned: Mapping[str, PolicyRun] | None = None,
                   style: StyleLike = "web") -> dict:
    return _time_series(runs, "cost", "Cluster cost over time", "Cost C (per hour)", pinned=pinned, style=style)


@figure_function
def objective_over_time(runs: Mapping[str, PolicyRun], pinned: Mapping[str, PolicyRun] | None = None,
                        style: StyleLike = "web") -> dict:
    return _time_series(runs, "objective", "Objective over time", "Objective F", pinned=pinned, style=style)


PAPER_FIGURES = (
    "cost_heatmap",
    "latency_heatmap",
    "latency_surface_3d",
    "objective_heatmap",
    "policy_trajectories",
    "latency_over_time",
    "cost_over_time",
    "objective_over_time",
)

DASHBOARD_FIGURES = (
    *PAPER_FIGURES, "throughput_over_time", "throughput_heatmap", "coordination_heatmap", "feasibility_heatmap",
    "policy_animation",
)


def figure_spec(stem: str, plane: Plane, runs: Mapping[str, PolicyRun], intensity: float | None = None,
                style: StyleLike = "web") -> dict:
    """One of DASHBOARD_FIGURES by its file stem, as plain data (workload-dependent surfaces at
    `intensity`). The animation exported as one figure is its first step without the controls."""
    x = _mean_intensity(plane) if intensity is None else intensity
    sla = plane.scenario.sla
    builders = {
        "cost_heatmap": lambda: heatmap.spec(plane, "cost", style=style),
        "latency_heatmap": lambda: heatmap.spec(plane, "latency", style=style),
        "latency_surface_3d": lambda: surface_3d.spec(plane, "latency", style=style),
        "objective_heatmap": lambda: heatmap.spec(plane, "objective", x, mark_optima=True, style=style),
        "policy_trajectories": lambda: policy_trajectories.spec(plane, runs, style=style),
        "latency_over_time": lambda: latency_over_time.spec(runs, sla.max_latency, style=style),
        "cost_over_time": lambda: cost_over_time.spec(runs, style=style),
        "objective_over_time": lambda: objective_over_time.spec(runs, style=style),
        "throughput_over_time": lambda: throughput_over_time.spec(runs, sla.throughput_buffer, style=style),
        "throughput_heatmap": lambda: heatmap.spec(plane, "throughput", x, style=style),
        "coordination_heatmap": lambda: heatmap.spec(plane, "coordination", x, style=style),
        "feasibility_heatmap": lambda: heatmap.spec(plane, "feasibility", x, mark_optima=True, style=style),
        "policy_animation": lambda: animated_trajectories.spec(plane, runs, style=style, controls=style == "web"),
    }
    if stem not in builders:
        raise ValueError(f"unknown figure {stem!r}; choose one of {', '.join(DASHBOARD_FIGURES)}")
    return builders[stem]()


def build_figure(stem: str, plane: Plane, runs: Mapping[str, PolicyRun], intensity: float | None = None,
                 style: StyleLike = "web", still: bool = False) -> go.Figure:
    """`figure_spec` as a go.Figure; `still=True` draws the animation without its controls."""
    if still and stem == "policy_animation":
        return animated_trajectories(plane, runs, style=style, controls=False)
    return go.Figure(figure_spec(stem, plane, runs, intensity, style))


def paper_figures(plane: Plane, runs: Mapping[str, PolicyRun], style: StyleLike = "web") -> dict[str, go.Figure]:
    """The paper's eight figures, keyed by their file stems."""
    return {stem: build_figure(stem, plane, runs, style=style) for stem in PAPER_FIGURES}


def dashboard_figures(plane: Plane, runs: Mapping[str, PolicyRun], intensity: float | None = None,
                      style: StyleLike = "web") -> dict[str, go.Figure]:
    """Every figure the dashboard shows, keyed by file stem: the paper's eight and the rest."""
    return {stem: build_figure(stem, plane, runs, intensity, style) for stem in DASHBOARD_FIGURES}


TIER_COLORS = ["#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#999999"]
"""Okabe-Ito, for figures coloured by tier rather than by policy."""
TIER_SYMBOLS = ["circle", "square", "diamond", "triangle-up", "cross", "x", "pentagon", "star"]


@figure_function
def calibration_fit(fit, style: StyleLike = "web") -> dict:
    """Measured against modelled: latency on the left, throughput on the right, one colour
    per tier, the identity line in each panel, every point labelled "H x tier" on hover."""
    s = get_style(style)
    p = fit.points
    tiers = list(dict.fromkeys(p["tier"]))
    traces = []
    for axis, what, name in (("", "latency", "Latency"), ("2", "throughput", "Throughput")):
        measured, modelled = p[f"{what}_measured"].to_numpy(), p[f"{what}_modelled"].to_numpy()
        lo, hi = float(min(measured.min(), modelled.min())), float(max(measured.max(), modelled.max()))
        pad = 0.05 * (hi - lo or hi or 1.0)
        traces.append(dict(
            type="scatter", x=[lo - pad, hi + pad], y=[lo - pad, hi + pad], mode="lines", xaxis=f"x{axis}",
            yaxis=f"y{axis}", name="measured = modelled", legendgroup="identity", showlegend=axis == "",
            line=dict(color="#888888", dash="dash", width=1.5), hoverinfo="skip",
        ))
        fmt = ".4g" if what == "latency" else ",.0f"
        for order, tier in enumerate(tiers):
            rows = p[p["tier"] == tier]
            color = TIER_COLORS[order % len(TIER_COLORS)]
            traces.append(dict(
                type="scatter", x=rows[f"{what}_measured"].to_numpy(), y=rows[f"{what}_modelled"].to_numpy(),
                mode="markers", xaxis=f"x{axis}", yaxis=f"y{axis}", name=html.escape(tier), legendgroup=tier,
                showlegend=axis == "", marker=dict(size=s.marker_size * 1.25, color=color,
                                                   symbol=TIER_SYMBOLS[order % len(TIER_SYMBOLS)],
                                                   line=dict(width=1, color="#FFFFFF")),
                customdata=np.stack([rows["label"].map(html.escape), rows[f"{what}_residual"],
                                     rows[f"{what}_relative"], rows["source"].map(html.escape)], axis=-1),
                hovertemplate=(f"<b>%{{customdata[0]}}</b><br>{name} measured %{{x:{fmt}}}, modelled %{{y:{fmt}}}"
                               f"<br>residual %{{customdata[1]:+{fmt}}} (%{{customdata[2]:+.1%}})"
                               "<br>%{customdata[3]}<extra></extra>"),
            ))
    title = (f"Measured against modelled: latency R² {r2_text(fit.r2_latency)}, "
             f"throughput R² {r2_text(fit.r2_throughput)}")
    legend = [t["name"] for t in traces if t["showlegend"]]
    layout = _layout(s, title, "each point one measured configuration; on the dashed line the model reproduces it "
                               "exactly", legend)
    layout.update(
        xaxis=dict(domain=[0, 0.42], title=dict(text=f"Measured latency ({LATENCY_UNIT})"), zeroline=False),
        yaxis=dict(title=dict(text="Modelled latency"), zeroline=False),
        xaxis2=dict(domain=[0.58, 1], anchor="y2", title=dict(text="Measured throughput"), zeroline=False),
        yaxis2=dict(anchor="x2", title=dict(text="Modelled throughput"), zeroline=False),
    )
    return dict(data=traces, layout=layout)


@figure_function
def throughput_fit(points, title: str, style: StyleLike = "web") -> dict:
    """A throughput-only fit: measured and modelled throughput against the node count, one colour per tier.

    `points` has nodes, tier, measured and modelled columns (data.cassandra.ThroughputFit.points)."""
    s = get_style(style)
    traces = []
    for order, (tier, rows) in enumerate(points.groupby("tier", sort=False)):
        color, tier = TIER_COLORS[order % len(TIER_COLORS)], html.escape(str(tier))
        traces.append(dict(type="scatter", x=rows["nodes"].to_numpy(), y=rows["measured"].to_numpy(), mode="markers", name=f"{tier}: measured",
                           marker=dict(size=s.marker_size * 1.4, color=color),
                           hovertemplate=f"{tier}, %{{x}} nodes: measured %{{y:,.0f}}<extra></extra>"))
        traces.append(dict(type="scatter", x=rows["nodes"].to_numpy(), y=rows["modelled"].to_numpy(), mode="lines+markers",
                           name=f"{tier}: model", line=dict(color=color, dash="dash"),
                           marker=dict(size=s.marker_size * 0.8, color=color, symbol="x"),
                           hovertemplate=f"{tier}, %{{x}} nodes: modelled %{{y:,.0f}}<extra></extra>"))
    layout = _layout(s, title, legend=[t["name"] for t in traces])
    layout.update(xaxis=dict(title=dict(text=NODES_AXIS)),
                  yaxis=dict(title=dict(text="Throughput (per second)"), rangemode="tozero"))
    return dict(data=traces, layout=layout)
