"""A tuning study running off the caller's thread, for the dashboard: start, follow, cancel.

`start_tune` returns a `TuneJob` whose `progress()` and `cancel()` any thread may call.
The study runs in one background thread; its trials are evaluated through a `Map`
(executors.serial_map in that thread by default; executors.executor_map(pool) for a process
pool, or executors.dask_map(client) for Dask), so a worker pool can take over the evaluation
without the page changing. Studies are stored as SQLite files under `study_files.studies_dir()`, a
user cache directory, never the package folder.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path

from ...model.scenario import Scenario
from .executors import Map, serial_map
from .results import best_row, trials_frame
from .results import outputs as study_outputs
from .search import Run, optimize
from .spec import TuneSpec
from .study import load_study, open_storage, study_basis
from .study_files import check_name, storage_url
from .traces import TraceSet


@dataclass
class Snapshot:
    state: str  # "running", "done", "cancelled" or "failed"
    finished: int
    wanted: int
    best: dict | None
    error: str | None


class TuneJob:
    """One study being optimized in a background thread."""

    def __init__(self, scenario: Scenario, spec: TuneSpec, traces: TraceSet, name: str,
                 folder: Path | None = None, mapper: Map = serial_map):
        self.scenario, self.spec, self.traces, self.name = scenario, spec, traces, check_name(name)
        self.url = storage_url(name, folder)
        self.study = load_study(spec, open_storage(self.url), name, study_basis(scenario, traces))
        frame = trials_frame(self.study, spec)
        self._lock = threading.Lock()
        self._snapshot = Snapshot("running", int((frame.state == "COMPLETE").sum()), spec.trials,
                                  best_row(frame), None)
        self._run = Run()
        self._mapper = mapper
        self._thread = threading.Thread(target=self._main, name=f"tune-{name}", daemon=True)

    def start(self) -> TuneJob:
        self._thread.start()
        return self

    def _update(self, **changes) -> None:
        with self._lock:
            self._snapshot = Snapshot(**{**self._snapshot.__dict__, **changes})

    def _main(self) -> None:
        try:
            optimize(self.scenario, self.spec, self.traces, self.study, self._mapper,
                     lambda done, wanted, best: self._update(finished=done, wanted=wanted, best=best), self._run)
            self._update(state="cancelled" if self._run.cancel.is_set() else "done")
        except Exception as exc:  # reported on the page; the thread must not die silently
            self._update(state="failed", error=f"{type(exc).__name__}: {exc}")

    def progress(self) -> Snapshot:
        with self._lock:
            return self._snapshot

    def cancel(self) -> None:
        self._run.cancel.set()

    def wait(self, timeout: float | None = None) -> bool:
        self._thread.join(timeout)
        return not self._thread.is_alive()

    def outputs(self) -> dict[str, str]:
        return study_outputs(self.scenario, self.spec, self.traces, self.study, self.name)


def start_tune(scenario: Scenario, spec: TuneSpec, traces: TraceSet, name: str, folder: Path | None = None,
               mapper: Map = serial_map) -> TuneJob:
    """Open (or resume) the study `name` and optimize it in a background thread."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)  # progress() reports; no log line per trial
    return TuneJob(scenario, spec, traces, name, folder, mapper).start()
