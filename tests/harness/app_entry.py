"""Starts the dashboard exactly as app.py does, for AppTest.

AppTest resets Streamlit's "pages/ directory" detection before every run, and a
`pages/` folder beside the script then switches reruns to the old multipage mode,
which skips app.py. Running the same `run()` from a folder without `pages/`
avoids that quirk; the real server is unaffected.
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from app import run  # noqa: E402

run()
