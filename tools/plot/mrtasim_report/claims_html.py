"""index.html of a claims directory (docs/claims.md): the study, one row
per claim of point 0 with its verdict and interval, the figure, and with
--vary the sensitivity table, the readings (the nearest one under which
every claim holds marked) and the verdicts per point. Every text from the
input files is escaped."""

from .claims import (CLAIMS_FILE, READINGS_FILE, SENSITIVITY_FILE, VERDICTS, claimed_text,
                     fmt_level, fmt_needed, interval_text, nearest_reading)
from .html import CSS, esc, figures_section

CLAIMS_CSS = """
td.v-holds { color: #2e8540; font-weight: bold; }
td.v-fails { color: #c0392b; font-weight: bold; }
td.v-undecided { color: #b9770e; font-weight: bold; }
td.v-invalid { color: #6f6f6f; font-weight: bold; }
tr.nearest td, tr.nearest th { background: #e3f2e6; }
code.expr { font-size: 0.9em; color: #444; }
table.claims th, table.claims td.num { white-space: nowrap; }
p.nearest { font-weight: bold; }
details { margin: 0.5em 0; }
"""


def plural(count, word, words=None):
    return f"{count} {word if count == 1 else (words or word + 's')}"


def verdict_cell(verdict):
    return f'<td class="v-{esc(verdict)}">{esc(verdict)}</td>'


def counts_text(counts):
    """'3 hold, 1 fails, 2 undecided, 1 invalid', leaving out the zeros."""
    words = {"holds": ("holds", "hold"), "fails": ("fails", "fail"),
             "undecided": ("undecided", "undecided"), "invalid": ("invalid", "invalid")}
    parts = [f"{counts[v]} {words[v][0] if counts[v] == 1 else words[v][1]}"
             for v in VERDICTS if counts[v]]
    return ", ".join(parts) or "none"


def study_table(claims):
    rows = [("study", claims.name)]
    if claims.confidence is not None:
        rows.append(("confidence", f"{100 * claims.confidence:g} % family-wise (Holm's "
                     "correction over the file's claims at each point)"))
    rows.append(("claims", f"{len(claims.reference)}: {counts_text(claims.counts())} at "
                 "point 0"))
    if claims.table.keys:
        for i, key in enumerate(claims.table.keys):
            values = list(dict.fromkeys(v[i] for v in claims.points.values()))
            rows.append((f"{key} (varied)", ", ".join(values)))
    rows.append(("points", plural(len(claims.points), "point")
                 + (f"; point 0 (the reference reading): {claims.point_text(0)}"
                    if claims.table.keys else "")))
    for sid, description in claims.scenarios:
        rows.append((f"scenario {sid}", description or "\u2013"))
    return ('<table class="meta">\n'
            + "\n".join(f"<tr><th>{esc(a)}</th><td>{esc(b)}</td></tr>" for a, b in rows)
            + "\n</table>")


def claims_table(claims):
    """One row per claim of point 0, in file order."""
    out = ['<div class="wide"><table class="results claims">',
           "<thead><tr><th>claim</th><th>text</th><th>verdict</th><th>comparison</th>"
           "<th>estimate [interval]</th><th>claimed</th><th>level</th><th>n</th>"
           "<th>p (uncorrected)</th><th>replications needed</th><th>note</th></tr></thead>",
           "<tbody>"]
    for row in claims.reference:
        text = esc(row.text)
        expr, scenario, margin = claims.expressions.get(row.claim, ("", "", ""))
        if expr:
            extra = ", ".join(x for x in (f"scenario {scenario}" if scenario else "",
                                          f"margin {margin}" if margin else "") if x)
            text += (f'<br/><code class="expr">{esc(expr)}</code>'
                     + (f' <span class="ci">({esc(extra)})</span>' if extra else ""))
        needed = fmt_needed(row)
        p_value = "\u2013" if row.p_value is None else f"{row.p_value:.3g}"
        cells = [f"<th>{esc(row.claim)}</th>", f"<td>{text}</td>", verdict_cell(row.verdict),
                 f"<td><code>{esc(row.comparison)}</code></td>",
                 f'<td class="num">{esc(interval_text(row))}</td>',
                 f'<td class="num">{esc(claimed_text(row) or chr(8211))}</td>',
                 f'<td class="num">{esc(fmt_level(row.level))}</td>',
                 f'<td class="num">{esc(row.n)}</td>', f'<td class="num">{esc(p_value)}</td>',
                 f'<td class="num">{esc(needed or chr(8211))}</td>', f"<td>{esc(row.note)}</td>"]
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


def sensitivity_table(claims):
    out = ['<div class="wide"><table class="results sensitivity">',
           "<thead><tr><th>claim</th><th>reference verdict</th>"
           + "".join(f"<th>{esc(v)}</th>" for v in VERDICTS)
           + "<th>flipped by (one choice from point 0)</th></tr></thead>", "<tbody>"]
    for row in claims.sensitivity:
        flipped = "<br/>".join(esc(x) for x in row.flipped_by) or "&#8211;"
        out.append(f"<tr><th>{esc(row.claim)}</th>{verdict_cell(row.reference)}"
                   + "".join(f'<td class="num">{esc(row.counts[v])}</td>' for v in VERDICTS)
                   + f"<td>{flipped}</td></tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


def nearest_text(claims, nearest):
    """The sentence on the nearest reading under which every claim holds,
    or that none does and where the most claims hold."""
    readings = claims.readings
    if nearest is not None:
        if nearest.point == 0:
            return "Every claim holds at point 0, the reference reading itself."
        values = ", ".join(f"{k}={v}" for k, v in zip(claims.table.keys, nearest.values))
        return (f"Nearest reading under which every claim holds: point {nearest.point} "
                f"({values}), {plural(nearest.changes, 'change')} from point 0.")
    most = max(r.counts["holds"] for r in readings)
    total = max(sum(r.counts.values()) for r in readings)
    if most == 0:
        return "No reading makes every claim hold; no claim holds at any point."
    where = [r for r in readings if r.counts["holds"] == most]
    points = "; ".join(f"point {r.point} ("
                       + ", ".join(f"{k}={v}" for k, v in zip(claims.table.keys, r.values))
                       + ")" for r in where)
    return (f"No reading makes every claim hold. The most claims hold ({most} of {total}) "
            f"at {points}.")


def readings_table(claims, nearest):
    keys = claims.table.keys
    out = ['<div class="wide"><table class="results readings">',
           "<thead><tr><th>point</th>" + "".join(f"<th>{esc(k)}</th>" for k in keys)
           + "<th>changes</th>" + "".join(f"<th>{esc(v)}</th>" for v in VERDICTS)
           + "</tr></thead>", "<tbody>"]
    for row in claims.readings:
        mark = nearest is not None and row.point == nearest.point
        out.append(('<tr class="nearest" title="the nearest reading where every claim holds">'
                    if mark else "<tr>")
                   + f'<td class="num">{esc(row.point)}</td>'
                   + "".join(f"<td>{esc(v)}</td>" for v in row.values)
                   + f'<td class="num">{esc(row.changes)}</td>'
                   + "".join(f'<td class="num">{esc(row.counts[v])}</td>' for v in VERDICTS)
                   + "</tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


def verdicts_table(claims):
    """The verdict of every claim (columns) at every point (rows), from claims.csv."""
    keys = claims.table.keys
    ids = [row.claim for row in claims.reference]
    verdicts = {(row.point, row.claim): row.verdict for row in claims.table}
    out = ['<div class="wide"><table class="results verdicts">',
           "<thead><tr><th>point</th>" + "".join(f"<th>{esc(k)}</th>" for k in keys)
           + "".join(f"<th>{esc(c)}</th>" for c in ids) + "</tr></thead>", "<tbody>"]
    for p, values in claims.points.items():
        cells = [f'<td class="num">{esc(p)}</td>'] + [f"<td>{esc(v)}</td>" for v in values]
        for c in ids:
            v = verdicts.get((p, c))
            cells.append(verdict_cell(v) if v else '<td class="ci">(no row)</td>')
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


def claims_index_html(claims, figures):
    title = f"{claims.name}: claims"
    several = len(claims.points) > 1
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8"/>',
             '<meta name="viewport" content="width=device-width, initial-scale=1"/>',
             f"<title>{esc(title)}</title>", f"<style>{CSS}{CLAIMS_CSS}</style>", "</head>",
             "<body>", f"<h1>{esc(title)}</h1>", '<section id="study">', "<h2>Study</h2>",
             study_table(claims)]
    if claims.scenarios:
        parts.append("<p>Each scenario's runs are a sweep directory "
                     "<code>DIR/&lt;scenario id&gt;/</code>; <code>mrtasim report</code> on it "
                     "draws its figures.</p>")
    if claims.toml_text is not None:
        parts += ["<details><summary>The claims file, <code>claims.toml</code></summary>",
                  f"<pre>{esc(claims.toml_text)}</pre>", "</details>"]
    parts += ["</section>", '<section id="claims">', "<h2>Claims</h2>"]
    if several:
        parts.append(f'<p class="summary">{esc(CLAIMS_FILE)} has '
                     f"{esc(plural(len(claims.points), 'point'))}; this table and the figure "
                     f"show point 0 only, the reference reading "
                     f"({esc(claims.point_text(0))}).</p>")
    parts += [claims_table(claims),
              "<p>A claim <b>holds</b> or <b>fails</b> when its interval lies on one side of "
              "the claimed threshold, at its level (Holm's correction over the file's "
              "claims); an <b>undecided</b> one straddles it, and <i>replications needed</i> "
              "forecasts the n that would likely decide it, from the observed mean and "
              "spread; an <b>invalid</b> one could not be judged (see its note). The interval "
              "is that of the comparison that decides the claim.</p>", "</section>"]
    parts += figures_section(figures)
    if claims.sensitivity is not None or claims.readings is not None:
        parts += ['<section id="sensitivity">', "<h2>Sensitivity to the modelling choices</h2>"]
        if claims.sensitivity is not None:
            parts += [f"<p>From {esc(SENSITIVITY_FILE)}: the verdict at point 0, how many "
                      "points give each verdict, and every reading that differs from point 0 "
                      "in one choice and gives another verdict.</p>",
                      sensitivity_table(claims)]
        if claims.readings is not None:
            nearest = nearest_reading(claims.readings)
            parts += [f'<p class="nearest">{esc(nearest_text(claims, nearest))}</p>',
                      f"<p>From {esc(READINGS_FILE)}: per point, how many choices differ from "
                      "point 0 and how many claims get each verdict"
                      + ("; the highlighted row is the nearest reading under which every "
                         "claim holds" if nearest is not None else "") + ".</p>",
                      readings_table(claims, nearest)]
        parts.append("</section>")
    if several:
        parts += ['<section id="verdicts">', "<h2>Verdicts per point</h2>",
                  f"<p>From {esc(CLAIMS_FILE)}: the verdict of every claim at every point.</p>",
                  verdicts_table(claims), "</section>"]
    parts += ["</body>", "</html>", ""]
    return "\n".join(parts)
