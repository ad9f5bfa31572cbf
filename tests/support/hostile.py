"""Hostile input shared by the AppTest and the browser security tests: Markdown and HTML in every name, and a
pickle that leaves a mark when it is unpickled."""

from pathlib import Path

from scaling_plane import load_preset
from scaling_plane.model.scenario import Source

HOSTILE_NAME = "![x](http://example.invalid/pixel.png) <img src=x onerror=alert(1)> **b** $y$ :smile: :streamlit:"
HOSTILE_TIERS = ["[click](javascript:alert(1))", "<img src=x onerror=alert(1)>", "**big** _it_ `c` ~~s~~ $x$",
                 ":red[x] :material/home: a@example.invalid"]
HOSTILE_DETAIL = "[click](javascript:alert(1)) ![x](http://example.invalid/pixel.png) <b>bold</b> # h"


def hostile_scenario():
    paper = load_preset()
    tiers = [{**t.model_dump(), "name": name} for t, name in zip(paper.tiers, HOSTILE_TIERS, strict=True)]
    scenario = paper.with_tiers(tiers, Source(kind="edited", name="by hand", detail=HOSTILE_DETAIL))
    return scenario.updated(name=HOSTILE_NAME)


class Unpickled:
    """Unpickling this object opens (and so creates) the marker file: the proof that it happened."""

    def __init__(self, marker: Path):
        self.marker = str(marker)

    def __reduce__(self):
        return open, (self.marker, "w")
