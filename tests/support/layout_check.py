"""Text layout measured in a real Chromium: every text box of a figure (an exported SVG, or a
live chart on a page) inside the figure, and no two text boxes overlapping."""

from __future__ import annotations

# For each root (an <svg> or a chart's .js-plotly-plot): the visible text boxes, any box
# outside the root, and every pair of boxes that overlap by more than a pixel each way.
MEASURE = """
(selector) => {
  const out = [];
  for (const [n, root] of [...document.querySelectorAll(selector)].entries()) {
    const box = root.getBoundingClientRect();
    const texts = [];
    for (const el of root.querySelectorAll('text')) {
      const t = (el.textContent || '').trim();
      if (!t) continue;
      const style = getComputedStyle(el);
      if (style.display === 'none' || style.visibility === 'hidden' || +style.opacity === 0) continue;
      if (el.closest('.hoverlayer, .modebar-container, [data-unformatted=""]')) continue;
      const r = el.getBoundingClientRect();
      if (r.width < 0.5 || r.height < 0.5) continue;
      texts.push({t, l: r.left, r: r.right, top: r.top, b: r.bottom});
    }
    const outside = texts.filter(x => x.l < box.left - 1 || x.r > box.right + 1 || x.top < box.top - 1 || x.b > box.bottom + 1)
      .map(x => x.t);
    const overlaps = [];
    for (let i = 0; i < texts.length; i++) for (let j = i + 1; j < texts.length; j++) {
      const a = texts[i], b = texts[j];
      const w = Math.min(a.r, b.r) - Math.max(a.l, b.l), h = Math.min(a.b, b.b) - Math.max(a.top, b.top);
      if (w > 1 && h > 1) overlaps.push([a.t, b.t]);
    }
    out.push({n, id: root.id || root.closest('[class*=st-key-]')?.className.match(/st-key-[^ ]+/)?.[0] || String(n),
              texts: texts.length, outside, overlaps});
  }
  return out;
}
"""


def problems(results: list[dict]) -> list[str]:
    out = []
    for r in results:
        if r["outside"]:
            out.append(f"{r['id']}: text outside the figure: {r['outside'][:5]}")
        if r["overlaps"]:
            out.append(f"{r['id']}: overlapping text: {r['overlaps'][:5]}")
    return out
