import io
import zipfile

import streamlit as st

from scaling_plane import export, figures, summary_frame
from scaling_plane.ui import cache, frame

scenario = frame.current_scenario()
plane = cache.plane(scenario)
runs = cache.policy_runs(scenario)

st.title("Export")
st.markdown(
    "Every figure of the dashboard for slides and papers, the per-step results and the summary as CSV, and the "
    "scenario itself as JSON so anyone can reproduce them. Each chart's camera icon also saves a PNG."
)

chromium = export.find_chromium()
formats = export.FORMATS if chromium else ("html",)
if not chromium:
    st.warning("No Chrome or Chromium was found on the server, so PNG, SVG and PDF are unavailable; "
               "HTML and CSV still work. Install chromium (apt-get install chromium) to enable them.")

intensity = frame.surface_intensity(scenario)
c1, c2 = st.columns([1, 3])
fmt = c1.radio("Figure format", formats, horizontal=False, key="export_format",
               help="PNG at 2x scale, vector SVG and PDF, or interactive self-contained HTML.")
c2.caption(
    f"{len(figures.DASHBOARD_FIGURES)} figures. Workload-dependent heatmaps are drawn at intensity "
    f"{intensity:g} "
    "(set it on the Surfaces page). The animation is exported as its first frame in static formats."
)

token = (scenario.to_json(), fmt, intensity)
rendered = st.session_state.get("export_rendered")
if rendered is None or rendered[0] != token:
    rendered = None
if c2.button(f"Render all figures as {fmt.upper()}", type="primary", icon=":material/image:", disabled=rendered is not None):
    progress = c2.progress(0.0, text="Rendering...")
    files: dict[str, bytes] = {}
    figs = figures.dashboard_figures(plane, runs, intensity)
    try:
        for n, (stem, fig) in enumerate(figs.items()):
            progress.progress(n / len(figs), text=f"Rendering {stem}.{fmt} ({n + 1} of {len(figs)})")
            files[stem] = export.figure_bytes(fig, fmt)
    except export.ExportError as exc:
        progress.empty()
        c2.error(str(exc))
    else:
        progress.progress(1.0, text="Done")
        rendered = (token, files)
        st.session_state.export_rendered = rendered

if rendered is not None:
    files = rendered[1]
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as zf:
        for stem, data in files.items():
            zf.writestr(f"{stem}.{fmt}", data)
        zf.writestr("scenario.json", scenario.to_json())
    c2.download_button(f"Download all {len(files)} as a zip", buffer.getvalue(), file_name=f"scaling-plane-{fmt}.zip",
                       mime="application/zip", icon=":material/folder_zip:", key="zip")
    mime = {"png": "image/png", "svg": "image/svg+xml", "pdf": "application/pdf", "html": "text/html"}[fmt]
    cols = st.columns(4)
    for n, (stem, data) in enumerate(files.items()):
        cols[n % 4].download_button(f"{stem}.{fmt}", data, file_name=f"{stem}.{fmt}", mime=mime, key=f"dl-{stem}",
                                    width="stretch")

st.subheader("Data")
summary = summary_frame(runs)
cols = st.columns(4)
cols[0].download_button("Summary CSV", summary.to_csv(index=False), file_name="summary.csv", mime="text/csv",
                        width="stretch", key="summary_csv")
for n, (key, run) in enumerate(runs.items(), start=1):
    cols[n].download_button(f"{run.label} steps CSV", run.steps.to_csv(index=False), file_name=f"{key}_steps.csv",
                            mime="text/csv", width="stretch", key=f"steps_csv_{key}")
st.download_button("Scenario JSON", scenario.to_json(), file_name="scenario.json", mime="application/json",
                   key="scenario_json")
