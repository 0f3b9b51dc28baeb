"""index.html: the tables of a result or sweep directory and the page
that shows them with the figures. Every text from the input files is
escaped."""

import html

from .layout import MAX_PANELS
from .readers import Value
from .result import PRIORITIES
from .sweep import SWEEP_TABLE_METRIC

CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1100px;
       padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.45em; }
div.wide { overflow-x: auto; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
table.meta th { text-align: left; }
.ci { color: #666; font-size: 0.85em; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #e5e5e5; }
figcaption { font-size: 0.9em; color: #444; margin-top: 0.3em; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
.error { color: #a00; }
"""


def esc(text):
    return html.escape(str(text), quote=True)


def fmt_value(v, digits):
    if v is None:
        return "&#8211;"
    text = esc(f"{v.mean:.{digits}f}")
    if v.has_ci:
        half = (v.high - v.low) / 2
        text += f' <span class="ci">&#177;&#160;{esc(f"{half:.{digits}f}")}</span>'
    return text


def results_table(result):
    digits_count = 1 if result.replicated else 0
    cols = ([(f"completed_{p}", digits_count) for p in PRIORITIES]
            + [(f"failed_{p}", digits_count) for p in PRIORITIES]
            + [("cpu_payload", 1), ("cpu_overhead", 1), ("mem_payload", 1),
               ("mem_overhead", 1), ("transfers_succeeded", digits_count),
               ("transfers_failed", digits_count)])
    extra = [m for m in ("preemptions", "messages")
             if any(m in result.values[n] for n in result.allocators)]
    # Mean decision time: from aggregate.csv when it has it, else summary.json.
    times = {n: result.values[n].get("decision_mean_us")
             or (Value(result.timing[n]) if n in result.timing else None)
             for n in result.allocators}
    timing = any(v is not None for v in times.values())
    out = ['<div class="wide"><table class="results">',
           '<thead><tr><th rowspan="2">allocator</th><th colspan="3">completed</th>'
           '<th colspan="3">failed</th><th colspan="2">CPU load %</th>'
           '<th colspan="2">memory load %</th><th colspan="2">transfer requests</th>'
           + "".join(f'<th rowspan="2">{esc(m)}</th>' for m in extra)
           + ('<th rowspan="2">decision time<br/>(&#181;s, mean)</th>' if timing else "")
           + "</tr>",
           "<tr>" + "".join(f"<th>P{p}</th>" for p in PRIORITIES) * 2
           + "<th>payload</th><th>overhead</th>" * 2
           + "<th>succeeded</th><th>failed</th></tr></thead>", "<tbody>"]
    for name in result.allocators:
        cells = [f"<th>{esc(name)}</th>"]
        for metric, digits in cols + [(m, digits_count) for m in extra]:
            value = fmt_value(result.values[name].get(metric), digits)
            cells.append(f'<td class="num">{value}</td>')
        if timing:
            cells.append(f'<td class="num">{fmt_value(times[name], 2)}</td>')
        out.append("<tr>" + "".join(cells) + "</tr>")
    span = len(cols) + len(extra) + (1 if timing else 0)
    for name, message in result.errors.items():
        out.append(f'<tr><th>{esc(name)}</th><td class="error" colspan="{span}">'
                   f"run failed: {esc(message)}</td></tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


def meta_table(result):
    rows = []
    labels = (("scenario", "scenario"), ("seed", "seed"), ("cycles", "cycles"),
              ("warmup", "warm-up (cycles)"), ("robots", "robots"), ("areas", "areas"),
              ("range", "transfer range"), ("mrtasim_version", "mrtasim version"))
    for key, label in labels:
        value = result.meta.get(key)
        if key == "range":
            value = result.range_text()
        if value is None:
            continue
        if key == "seed" and result.runs > 1:
            value = f"{value} (first of {result.runs} runs)"
        rows.append(f"<tr><th>{esc(label)}</th><td>{esc(value)}</td></tr>")
    if isinstance(result.meta.get("cycles"), int) and result.warmup is not None:
        rows.append(f"<tr><th>measurement window</th><td>cycles {esc(int(result.warmup))}"
                    f" .. {esc(result.meta['cycles'] - 1)}</td></tr>")
    rows.append(f"<tr><th>runs</th><td>{esc(result.runs)}"
                + (" (means with 95 % confidence intervals from aggregate.csv)"
                   if result.replicated and result.source.endswith("aggregate.csv") else
                   " (means with 95 % confidence intervals)" if result.replicated else "")
                + "</td></tr>")
    rows.append(f"<tr><th>allocators</th><td>{esc(', '.join(result.allocators))}</td></tr>")
    return '<table class="meta">\n' + "\n".join(rows) + "\n</table>"


def index_html(result, other, figures, scenario_text, scenario_name):
    title = f"mrtasim results: {result.scenario}"
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8"/>',
             '<meta name="viewport" content="width=device-width, initial-scale=1"/>',
             f"<title>{esc(title)}</title>", f"<style>{CSS}</style>", "</head>", "<body>",
             f"<h1>{esc(title)}</h1>", '<section id="scenario">', "<h2>Scenario</h2>",
             meta_table(result)]
    if scenario_text is not None:
        parts.append(f"<p>Scenario file <code>{esc(scenario_name)}</code>:</p>")
        parts.append(f"<pre>{esc(scenario_text)}</pre>")
    parts += ["</section>", '<section id="results">', "<h2>Results over the window</h2>",
              results_table(result),
              "<p>Counts are over the measurement window; load is the average robot's, "
              "in % of its capacity."
              + (" Values are means over the runs; &#177; is half the 95 % confidence "
                 "interval." if result.replicated else "") + "</p>", "</section>"]
    if other is not None:
        parts += ['<section id="compare">', f"<h2>Compared with {esc(other.label())}</h2>",
                  meta_table(other), results_table(other), "</section>"]
    parts += figures_section(figures)
    parts += ["</body>", "</html>", ""]
    return "\n".join(parts)


def figures_section(figures):
    """The figures of index.html: each PNG, linking to its SVG, with a caption."""
    parts = ['<section id="figures">', "<h2>Figures</h2>"]
    for stem, fig_title, caption in figures:
        parts += [f'<figure id="fig-{esc(stem)}">', f"<h3>{esc(fig_title)}</h3>",
                  f'<a href="{esc(stem)}.svg"><img src="{esc(stem)}.png" '
                  f'alt="{esc(fig_title)}"/></a>',
                  f'<figcaption>{esc(caption)} <a href="{esc(stem)}.svg">SVG</a>, '
                  f'<a href="{esc(stem)}.png">PNG</a>.</figcaption>', "</figure>"]
    parts.append("</section>")
    return parts


def sweep_table(sweep):
    """completed_window per point (rows) and allocator (columns)."""
    metric = SWEEP_TABLE_METRIC
    out = ['<div class="wide"><table class="results">',
           "<thead><tr><th>point</th>" + "".join(f"<th>{esc(k)}</th>" for k in sweep.keys)
           + "".join(f"<th>{esc(n)}</th>" for n in sweep.allocators) + "</tr></thead>",
           "<tbody>"]
    for p, values in enumerate(sweep.points):
        cells = [f'<td class="num">{p}</td>'] + [f"<td>{esc(v)}</td>" for v in values]
        for name in sweep.allocators:
            v = sweep.values.get((p, name, metric))
            text = fmt_value(v, 1)
            if v is None:
                text += ' <span class="ci">(no run)</span>'
            elif v.n < sweep.replications:
                text += f' <span class="ci">(n&#160;=&#160;{esc(v.n)})</span>'
            cells.append(f'<td class="num">{text}</td>')
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


def sweep_meta_table(sweep, layout):
    rows = [("scenario", sweep.scenario)]
    for k in sweep.keys:
        rows.append((f"{k} (varied)", ", ".join(sweep.distinct[k])))
    if sweep.where:
        rows.append(("where", sweep.where))
    rows.append(("x axis", layout.x + (" (log scale)" if layout.log else "")))
    if layout.panel_keys:
        rows.append(("panels", f"one per value of {', '.join(layout.panel_keys)}"
                     + (f" (the first {MAX_PANELS}; {layout.left_out} left out)"
                        if layout.left_out else "")))
    rows.append(("allocators", ", ".join(sweep.allocators)))
    for key, label in (("fingerprint", "fingerprint"), ("version", "mrtasim version")):
        if getattr(sweep, key):
            rows.append((label, getattr(sweep, key)))
    return ('<table class="meta">\n'
            + "\n".join(f"<tr><th>{esc(a)}</th><td>{esc(b)}</td></tr>" for a, b in rows)
            + "\n</table>")


def sweep_index_html(sweep, layout, figures, scenario_text, scenario_name):
    title = sweep.label()
    points = len(sweep.points)
    summary = (f"{points} point{'s' if points != 1 else ''}, {sweep.replications} "
               f"replication{'s' if sweep.replications != 1 else ''} each, "
               f"{len(sweep.allocators)} allocator{'s' if len(sweep.allocators) != 1 else ''} "
               f"({', '.join(sweep.allocators)})")
    line = esc(summary) + (f"; where <code>{esc(sweep.where)}</code>" if sweep.where else "")
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8"/>',
             '<meta name="viewport" content="width=device-width, initial-scale=1"/>',
             f"<title>{esc(title)}</title>", f"<style>{CSS}</style>", "</head>", "<body>",
             f"<h1>{esc(title)}</h1>", '<section id="sweep">', "<h2>Campaign</h2>",
             f'<p class="summary">{line}.</p>', sweep_meta_table(sweep, layout)]
    if scenario_text is not None:
        parts.append(f"<p>Scenario file <code>{esc(scenario_name)}</code>:</p>")
        parts.append(f"<pre>{esc(scenario_text)}</pre>")
    parts += ["</section>", '<section id="results">',
              "<h2>Tasks completed in the window</h2>", sweep_table(sweep),
              "<p>Per point and allocator, the mean over the runs of the point; &#177; is "
              "half the 95 % confidence interval; (n = k): only k runs finished, "
              "(no run): none did.</p>", "</section>"]
    parts += figures_section(figures)
    parts += ["</body>", "</html>", ""]
    return "\n".join(parts)
