"""Where the repository is, and the packaged files several tests read."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def nasa_trace() -> Path:
    """The NASA-HTTP trace the package ships (scaling_plane/data/traces, with its attribution)."""
    return ROOT / "scaling_plane" / "data" / "traces" / "nasa_http_1995_15min.csv"

