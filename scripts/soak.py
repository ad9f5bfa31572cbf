"""Soak: hundreds of sessions in waves against one server; does its memory level off?

    python scripts/soak.py [--waves 20] [--sessions 25] [--large 2]

Each wave opens `sessions` websocket sessions at once (scripts/load_test.py's Client:
Streamlit's protocol without a browser), each on the Overview page from a link to a
scenario of its own (the paper preset with its own objective weight), moves one slider,
and closes. `--large` of each wave's sessions open a 100,000-step trace instead (a
generated diurnal trace of the paper preset, about 40 MB of results each, over the
one-second budget, so the session presses Run and the run goes to a worker process);
they cycle through three such scenarios. After each wave the server's resident
memory (it and its children) is read once the closed sessions have had time to go
(server.disconnectedSessionTTL is 15 s: the settle is longer).

Memory levels off when the scenario cache is full (its byte bound, 512 MiB, and entry
bound, 64) and closed sessions are dropped: the table shows RSS per wave, and the
result says whether the last waves stayed within a few MiB of each other and under
the bound. tests/project/test_soak.py runs a short form and asserts it.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlencode

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from scaling_plane import load_preset  # noqa: E402
from scaling_plane.model import share  # noqa: E402
from scaling_plane.model.scenario import Source  # noqa: E402
from scaling_plane.model.traces import Diurnal, generate  # noqa: E402
from scripts import load_test, serve  # noqa: E402  (load_test: its websocket Client and the server's memory)

MiB = 2**20
BOUND = 1536 * MiB
"""The stated bound on the server's resident memory: about 300 MiB of its own, the scenario
cache's 512 MiB, the unpickled copies sessions hold while they draw, and headroom."""
LARGE_KINDS = 3


def small_query(g: int) -> str:
    return urlencode({share.PRESET: "paper", "weights.beta": json.dumps(10.0 + 0.01 * g)})


def large_query(g: int, steps: int = 100_000) -> str:
    spec = Diurnal(steps=steps, mean=100, amplitude=60, noise=5, seed=g % LARGE_KINDS)
    scenario = load_preset("paper").with_trace(generate(spec), Source.generated(spec))
    return urlencode(share.to_query(scenario, "paper"))


@dataclass
class Wave:
    sessions: int
    large: int
    failed: list[str]
    seconds: float
    rss: int
    active: int | None


async def visit(url: str, query: str) -> str | None:
    """One session: open the Overview from the link, move the max-latency slider, close. A problem or None."""
    client = load_test.Client(url, "")
    client.query = query
    try:
        await client.connect()
        await client.rerun()
        if "Run" in client.buttons:  # a large scenario waits for the click, then runs in a worker process
            await client.click("Run")
        problems = client.snapshot()["problems"]
        if "Max latency" in client.widgets:
            await client.move("Max latency", 12.0)
            problems += client.snapshot()["problems"]
        return "; ".join(problems) or None
    except (TimeoutError, OSError, KeyError) as exc:
        return f"{type(exc).__name__}: {exc}"
    finally:
        await client.close()


async def soak(waves: int = 20, sessions: int = 25, large: int = 2, settle: float = 20.0, large_steps: int = 100_000,
               server_args: tuple[str, ...] = ()) -> tuple[list[Wave], int, int]:
    """(per-wave results, RSS after one session, peak RSS). `settle` must outlast the server's
    disconnectedSessionTTL (15 s in the packaged config; `server_args` may change it)."""
    large_queries = [large_query(k, large_steps) for k in range(LARGE_KINDS)]
    server = serve.start(args=server_args)
    try:
        first = await visit(server.url, small_query(-1))
        if first:
            raise RuntimeError(f"a single session fails: {first}")
        rss_start = load_test.tree_rss(server.pid)
        results = []
        with load_test.RssSampler(server.pid, every=0.5) as sampler:
            for w in range(waves):
                queries = [large_queries[(w * large + i) % LARGE_KINDS] if i < large else small_query(w * sessions + i)
                           for i in range(sessions)]
                t0 = time.perf_counter()
                outcomes = await asyncio.gather(*(visit(server.url, q) for q in queries))
                seconds = time.perf_counter() - t0
                await asyncio.sleep(settle)  # closed sessions go after server.disconnectedSessionTTL
                await visit(server.url, small_query(-1))  # a touch, so that expired sessions are dropped
                metrics = load_test.server_metrics(server.url)
                results.append(Wave(sessions, large, [o for o in outcomes if o], seconds,
                                    load_test.tree_rss(server.pid), metrics["active_sessions"]))
                print(f"wave {w + 1}: {results[-1].rss / MiB:,.0f} MiB", file=sys.stderr)
            peak = sampler.peak
    finally:
        server.stop()
    return results, rss_start, peak


def levels_off(waves: list[Wave], last: int = 4, slack: int = 48 * MiB) -> bool:
    """Whether the RSS of the last `last` waves stays within `slack` of their first."""
    tail = [w.rss for w in waves[-last:]]
    return max(tail) - tail[0] <= slack


def table(waves: list[Wave], rss_start: int, peak: int) -> str:
    lines = ["| wave | sessions (large) | seconds | failed | RSS after |", "|---:|---:|---:|---:|---:|"]
    for i, w in enumerate(waves):
        lines.append(f"| {i + 1} | {w.sessions} ({w.large}) | {w.seconds:.1f} | {len(w.failed)} | {w.rss / MiB:,.0f} MiB |")
    total = sum(w.sessions for w in waves)
    lines.append(f"\n{total} sessions in {len(waves)} waves. RSS after one session {rss_start / MiB:,.0f} MiB, "
                 f"peak {peak / MiB:,.0f} MiB (bound {BOUND / MiB:,.0f} MiB); last four waves "
                 f"{'level' if levels_off(waves) else 'still growing'} "
                 f"(spread {(max(w.rss for w in waves[-4:]) - min(w.rss for w in waves[-4:])) / MiB:,.0f} MiB); "
                 f"median wave {statistics.median(w.seconds for w in waves):.1f} s.")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--waves", type=int, default=20)
    ap.add_argument("--sessions", type=int, default=25)
    ap.add_argument("--large", type=int, default=2, help="sessions per wave on a 100,000-step trace")
    args = ap.parse_args()
    waves, rss_start, peak = asyncio.run(soak(args.waves, args.sessions, args.large))
    print(table(waves, rss_start, peak))
    for i, w in enumerate(waves):
        for problem in w.failed:
            print(f"wave {i + 1}: {problem}")
    sys.exit(0 if peak <= BOUND and levels_off(waves) and not any(w.failed for w in waves) else 1)


if __name__ == "__main__":
    main()
