import io
import zipfile

import streamlit as st

from scaling_plane import figures, summary_frame
from scaling_plane.figures import export, video
from scaling_plane.ui import cache, charts, frame, state, work

scenario = frame.current_scenario(__file__)
plane = cache.plane(scenario)
runs = work.policy_runs(scenario)
n_steps = len(scenario.workload.intensities)

st.title("Export")
st.markdown(
    "Every figure of the dashboard for slides and papers, the per-step results and the summary as CSV, and the "
    "scenario itself as JSON so anyone can reproduce them. Each chart's camera icon also saves a PNG. A sweep's "
    "figures and its CSV are downloaded on the What if page, beside the sweep they show."
)

chromium = export.find_chromium()
formats = export.FORMATS if chromium else ("html",)
if not chromium:
    st.warning("No Chrome or Chromium was found on the server, so PNG, SVG and PDF are unavailable; "
               "HTML and CSV still work. Install chromium (apt-get install chromium) to enable them.")

intensity = frame.surface_intensity(scenario)
c1, c2, c3 = st.columns([1, 1, 2])
fmt = c1.radio("Figure format", formats, horizontal=False, key="export_format",
               help="PNG at the style's resolution, vector SVG and PDF, or interactive self-contained HTML.")
style = c2.radio("Figure style", figures.STYLE_NAMES, key="export_style", help=charts.STYLE_HELP)
c3.caption(
    f"{len(figures.DASHBOARD_FIGURES)} figures. Workload-dependent heatmaps are drawn at intensity "
    f"{figures.number(intensity)} (set it on the Surfaces page). In a static format the animation is one still "
    "without its player controls; below, it can be saved as a video."
)


def render(stem: str) -> bytes:
    return export.figure_bytes(figures.build_figure(stem, plane, runs, intensity, style, still=fmt != "html"), fmt,
                               style=style)


mime = {"png": "image/png", "svg": "image/svg+xml", "pdf": "application/pdf", "html": "text/html"}[fmt]
st.markdown("**One figure at a time**: each is drawn when you press its button.")
row = charts.button_row()
for stem in figures.DASHBOARD_FIGURES:
    row.download_button(f"{stem}.{fmt}", lambda stem=stem: render(stem), file_name=f"{stem}.{fmt}", mime=mime,
                        key=f"dl-{stem}", width="content", on_click="ignore")

st.markdown("**All of them at once**, with the scenario JSON, in one zip:")
token = (scenario.to_json(), fmt, style, intensity)
rendered = st.session_state.get(state.EXPORT_ZIP)
if rendered is not None and rendered[0] != token:
    rendered = None
if rendered is None and st.button(f"Render all figures as {fmt.upper()} ({style})", type="primary",
                                  icon=":material/image:"):
    progress = st.progress(0.0, text="Rendering...")
    buffer = io.BytesIO()
    try:
        with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as zf:
            for n, stem in enumerate(figures.DASHBOARD_FIGURES):
                progress.progress(n / len(figures.DASHBOARD_FIGURES),
                                  text=f"Rendering {stem}.{fmt} ({n + 1} of {len(figures.DASHBOARD_FIGURES)})")
                zf.writestr(f"{stem}.{fmt}", render(stem))
            zf.writestr("scenario.json", scenario.to_json())
    except export.ExportError as exc:
        progress.empty()
        st.error(str(exc))
    else:
        progress.empty()
        rendered = (token, buffer.getvalue())
        st.session_state[state.EXPORT_ZIP] = rendered
if rendered is not None:
    st.download_button(f"Download all {len(figures.DASHBOARD_FIGURES)} as a zip", rendered[1],
                       file_name=f"scaling-plane-{fmt}-{style}.zip", mime="application/zip",
                       icon=":material/folder_zip:", key="zip", type="primary", on_click="ignore")

st.subheader("The animation as a video")
if not chromium:
    st.info("Rendering the animation needs Chrome or Chromium on the server.")
elif video.missing():
    st.info(f"GIF and MP4 need {video.missing()}: `pip install 'scaling-plane[video]'` on the server.")
else:
    v1, v2, v3 = st.columns([1, 1, 2])
    kind = v1.radio("Video format", video.FORMATS, key="video_format",
                    help="GIF: plays anywhere, larger; MP4 (H.264): small, for slides and players.")
    fps = v2.number_input("Frames per second", 1, 30, 4, key="video_fps")
    first, last = v3.slider("Steps", 0, max(n_steps - 1, 1), (0, n_steps - 1), key="video_steps",
                            disabled=n_steps < 2, help="The range of steps the video shows, one frame per step.")
    last = min(last, n_steps - 1)
    frames = len(video.frame_steps(plane, first, last))
    vtoken = (scenario.to_json(), kind, fps, first, last, style)
    clip = st.session_state.get(state.EXPORT_VIDEO)
    if clip is not None and clip[0] != vtoken:
        clip = None
    if clip is None and st.button(f"Render {frames} frame{'s' if frames != 1 else ''} as {kind.upper()} ({style})",
                                  icon=":material/movie:"):
        bar = st.progress(0.0, text="Rendering frames...")
        try:
            data = video.render(plane, runs, kind, fps=fps, first=first, last=last, style=style,
                                progress=lambda done, total: bar.progress(
                                    done / total, text=f"Frame {done} of {total}"))
        except (export.ExportError, video.VideoError) as exc:
            bar.empty()
            st.error(str(exc))
        else:
            bar.empty()
            clip = (vtoken, data)
            st.session_state[state.EXPORT_VIDEO] = clip
    if clip is not None:
        st.download_button(f"Download policy_animation.{kind}", clip[1], file_name=f"policy_animation.{kind}",
                           mime=video.MIME[kind], key="video", type="primary", icon=":material/download:",
                           on_click="ignore")
    still = st.number_input("One step as a still (PNG, no player controls)", 0, n_steps - 1, 0, key="still_step")
    st.download_button(
        f"policy_animation_step{still}.png",
        lambda: export.figure_bytes(figures.animated_trajectories(plane, runs, style=style, controls=False,
                                                                  step=int(still)), "png", style=style),
        file_name=f"policy_animation_step{still}.png", mime="image/png", key="still", on_click="ignore")

st.subheader("Data")
summary = summary_frame(runs)
downloads = [("Summary CSV", summary.to_csv(index=False), "summary.csv", "summary_csv")] + [
    (f"{run.label} steps CSV", run.steps.to_csv(index=False), f"{key}_steps.csv", f"steps_csv_{key}")
    for key, run in runs.items()]
row = charts.button_row()
for label, data, name, key in downloads:
    row.download_button(label, data, file_name=name, mime="text/csv", width="content", key=key, on_click="ignore")
st.download_button("Scenario JSON", scenario.to_json(), file_name="scenario.json", mime="application/json",
                   key="scenario_json", on_click="ignore")
