"""Start the real dashboard server (`streamlit run app.py`, as users do) on a free port, and stop it.

The one place for this: the browser tests' session fixture (tests/conftest.py), the load test
and the dashboard benchmark all start their servers here.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Server:
    proc: subprocess.Popen
    url: str

    @property
    def pid(self) -> int:
        return self.proc.pid

    def stop(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def start(script: Path | str = "app.py", cwd: Path = ROOT, args: tuple[str, ...] = (), timeout: float = 60) -> Server:
    """Serve `script` from `cwd` (its .streamlit/config.toml applies) and wait until it is healthy.
    The server does not watch its source files: an edit while tests or a benchmark run does not
    reload the code under their sessions."""
    port = free_port()
    log = tempfile.TemporaryFile()  # a file, not a pipe: nobody reads it, and a full pipe would block the server
    proc = subprocess.Popen(
        [sys.executable, "-m", "streamlit", "run", str(script), "--server.port", str(port), "--server.headless",
         "true", "--server.fileWatcherType", "none", *args],
        cwd=cwd, stdout=log, stderr=subprocess.STDOUT, env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    server = Server(proc, f"http://localhost:{port}")
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        try:
            if urllib.request.urlopen(f"{server.url}/_stcore/health", timeout=2).read() == b"ok":
                return server
        except OSError:
            time.sleep(0.3)
    server.stop()
    log.seek(0)
    raise RuntimeError("streamlit did not start: " + log.read().decode(errors="replace")[-2000:])
