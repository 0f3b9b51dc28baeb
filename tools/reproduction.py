#!/usr/bin/env python3
"""Writes docs/reproduction.md and its figures from the result directories of
`mrtasim claims studies/published.toml` (the verdicts under the
specification) and of the same claims with --vary (the sensitivity
analysis). Run by tools/reproduce.sh; every sentence with a number comes from
the claims.csv, sensitivity.csv and readings.csv files, so the page is
regenerated, never edited by hand.

usage: tools/reproduction.py SPEC_DIR SENSITIVITY_DIR OUT_MD FIGURE_DIR
"""

import csv
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "plot"))

# What each varied key means (docs/scenarios.md, docs/allocators.md,
# docs/allocators-dqn.md), with the specification's reading first.
CHOICES = {
    "transfer.at_deadline": "a task at its deadline may still be transferred (model 10, "
                            "`transfer.at_deadline`)",
    "pauction.valid_bids": "which of P-Auction's bids are valid: any bid of the three branches, "
                           "or only bids above the -2 sentinel (model 10, `valid_bids`)",
    "preemption.evicted": "an evicted task restarts from scratch or resumes its remaining work "
                          "(model 5.4, `preemption.evicted`)",
    "pauction.run_fitting_first": "P-Auction's auctioneer first runs what fits and auctions the "
                                  "rest (\"As Auction\"), or auctions every task, bidding itself, "
                                  "before deciding its own queue (`pauction.run_fitting_first`)",
    "dqn.alpha2": "DQN's priority values V = [1, alpha2, alpha3] (model 6.5: [1, 0.3, 0.05])",
    "dqn.alpha3": "DQN's priority values (with dqn.alpha2)",
    "dqn.epsilon_decay": "DQN's exploration schedule: epsilon multiplied by this after each "
                         "training step (model 6.5: 0.995)",
}

VERDICT_WORDS = {"holds": "**holds**", "fails": "**fails**", "undecided": "is **undecided**",
                 "invalid": "is **invalid**"}


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def number(text):
    value = float(text)
    if abs(value) >= 100:
        return f"{value:.1f}"
    if abs(value) >= 1:
        return f"{value:.2f}"
    return f"{value:.3g}"


def interval(row):
    if row["verdict"] == "invalid":
        return row["note"]
    level = float(row["level"]) * 100
    return (f"`{row['comparison']}`: mean difference {number(row['estimate'])}, "
            f"{level:.2f} % interval [{number(row['ci_low'])}, {number(row['ci_high'])}] "
            f"against the threshold {row['relation']} {number(row['threshold'])}")


def needed(row):
    value = row["replications_needed"]
    if not value:
        return ""
    if value == "inf":
        return " No number of replications would decide it at the observed means."
    return (f" About {int(value):,} replications would likely decide it (a forecast from "
            f"the observed means and spreads).")


def reading_text(row, keys):
    return ", ".join(f"`{k}={row[k]}`" for k in keys)


def changed_text(row, reference, keys):
    """The choices of a reading that differ from the specification's."""
    changed = [f"`{k}={row[k]}`" for k in keys if row[k] != reference[k]]
    return ", ".join(changed) if changed else "none (the specification itself)"


def draw_sensitivity(claims, readings, keys, by_point, path_base, plt):
    colours = {"holds": "#1a9850", "fails": "#d73027", "undecided": "#fee08b",
               "invalid": "#999999"}
    order = sorted(range(len(readings)), key=lambda p: (int(readings[p]["changes"]), p))
    fig, ax = plt.subplots(figsize=(max(6, 0.14 * len(order) + 2.5), 0.38 * len(claims) + 1.6))
    for y, claim in enumerate(claims):
        for x, p in enumerate(order):
            verdict = by_point[(str(p), claim)]
            ax.add_patch(plt.Rectangle((x, y), 1, 1, color=colours[verdict], linewidth=0))
    ax.set_xlim(0, len(order))
    ax.set_ylim(len(claims), 0)
    ax.set_yticks([i + 0.5 for i in range(len(claims))])
    ax.set_yticklabels(claims)
    ax.set_xticks([x + 0.5 for x in range(len(order))])
    ax.set_xticklabels([readings[p]["changes"] for p in order], fontsize=6)
    ax.set_xlabel("readings, by the number of choices changed from the specification "
                  "(the leftmost is the specification)")
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colours.values()]
    ax.legend(handles, list(colours), loc="upper center", bbox_to_anchor=(0.5, -0.18 - 0.02 * 0),
              ncol=4, frameon=False)
    ax.set_title("Verdict of each published claim at each reading of the model")
    fig.tight_layout()
    fig.savefig(path_base + ".png", dpi=110)
    plt.close(fig)


def main(argv):
    if len(argv) != 5:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    spec_dir, sens_dir, out_md, figure_dir = argv[1:]
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    matplotlib.rcParams.update({"svg.hashsalt": "mrtasim", "font.size": 9})
    from mrtasim_report.claims import draw_claims_figure, read_claims_csv

    spec = read(os.path.join(spec_dir, "claims.csv"))
    sens = read(os.path.join(sens_dir, "claims.csv"))
    sensitivity = {row["claim"]: row for row in read(os.path.join(sens_dir, "sensitivity.csv"))}
    readings = read(os.path.join(sens_dir, "readings.csv"))
    with open(os.path.join(sens_dir, "readings.csv"), newline="") as f:
        header = next(csv.reader(f))
    keys = header[1:header.index("changes")]
    claims = [row["claim"] for row in spec]
    by_point = {(row["point"], row["claim"]): row["verdict"] for row in sens}
    rows_by_point = {(row["point"], row["claim"]): row for row in sens}

    os.makedirs(figure_dir, exist_ok=True)
    draw_claims_figure(read_claims_csv(os.path.join(spec_dir, "claims.csv")),
                       os.path.join(figure_dir, "claims"))
    # The page shows the PNGs (as docs/results.md does); the report keeps the SVGs.
    os.remove(os.path.join(figure_dir, "claims.svg"))
    draw_sensitivity(claims, readings, keys, by_point, os.path.join(figure_dir, "sensitivity"),
                     plt)
    figures = os.path.relpath(figure_dir, os.path.dirname(os.path.abspath(out_md)))

    n = spec[0]["n"] if spec else "?"
    counts = {v: sum(1 for r in spec if r["verdict"] == v) for v in VERDICT_WORDS}
    reference = readings[0]
    lines = []
    add = lines.append
    add("# The published study's conclusions, put to the test")
    add("")
    add("<!-- Generated by tools/reproduce.sh (tools/reproduction.py) from "
        "results/published-claims and results/published-sensitivity: do not edit by hand. -->")
    add("")
    add(f"The study behind model.md reported one run per experiment and drew its conclusions "
        f"from it. `studies/published.toml` states {len(spec)} of them as claims "
        f"(docs/claims.md), each judged here from paired replications: it **holds** when the "
        f"paired interval lies on its side, **fails** when it lies on the other, and is "
        f"**undecided** when it straddles, with Holm's correction over the {len(spec)} claims, "
        f"so that at each reading of the model the chance of any wrong verdict among them is "
        f"at most 5 %.")
    add("")
    add("```sh")
    add("mrtasim claims studies/published.toml            # the verdicts under the specification")
    add("bash tools/reproduce.sh                          # everything on this page, figures included")
    add("```")
    add("")
    add(f"## Under the model as specified ({n} replications)")
    add("")
    def count(k, one, many):
        return f"{k} {one if k == 1 else many}"
    add(f"Of the {len(spec)} claims, {count(counts['holds'], 'holds', 'hold')}, "
        f"{count(counts['fails'], 'fails', 'fail')} and "
        f"{count(counts['undecided'], 'is undecided', 'are undecided')} at n = {n}"
        + (f" ({counts['invalid']} invalid)" if counts["invalid"] else "") + ".")
    add("")
    add("| claim | verdict | deciding comparison | mean difference [interval] | to decide |")
    add("|---|---|---|---|---|")
    for row in spec:
        add(f"| {row['claim']} | {row['verdict']} | `{row['comparison']}` | "
            f"{number(row['estimate'])} [{number(row['ci_low'])}, {number(row['ci_high'])}] "
            f"{row['relation']} {number(row['threshold'])} | "
            f"{('~' + format(int(row['replications_needed']), ',')) if row['replications_needed'] not in ('', 'inf') else ('never' if row['replications_needed'] == 'inf' else '')} |")
    add("")
    add(f"![claims]({figures}/claims.png)")
    add("")
    add("Each row draws the comparison that decides the claim (for one that holds, the weakest "
        "of the parts that must all hold; for one that fails, the part that fails most "
        "clearly), its interval at the level its verdict was decided at, and the threshold.")
    add("")
    add("## The choices the paper leaves open")
    add("")
    add(f"The sensitivity analysis judges the same claims at every combination of "
        f"{len(keys) - (1 if 'dqn.alpha3' in keys and 'dqn.alpha2' in keys else 0)} documented "
        f"choices, {len(readings)} readings of the model, each with {n} replications "
        f"(`mrtasim claims studies/published.toml --vary ...`, see tools/reproduce.sh). The "
        f"specification's reading is point 0: {reading_text(reference, keys)}.")
    add("")
    for key in keys:
        if key == "dqn.alpha3" and "dqn.alpha2" in keys:
            continue
        values = sorted({r[key] for r in readings}, key=lambda v: [r[key] for r in readings].index(v))
        add(f"- `{key}` = {', '.join(values)}: {CHOICES.get(key, '')}")
    add("")
    add("A choice can change a claim's verdict without changing its numbers: Holm's "
        "step-down tests each claim at a level that depends on how many of the others are "
        "decided, so a claim near its threshold moves with them. The claim-by-claim section "
        "says where that is the only reason.")
    add("")
    add(f"![sensitivity]({figures}/sensitivity.png)")
    add("")
    add("## Claim by claim")
    add("")
    for row in spec:
        claim = row["claim"]
        s = sensitivity[claim]
        add(f"### {claim}: {row['text']}")
        add("")
        add(f"Under the specification it {VERDICT_WORDS[row['verdict']]}: {interval(row)}."
            + needed(row))
        add("")
        holding = [p for p in range(len(readings)) if by_point[(str(p), claim)] == "holds"]
        add(f"Over the {len(readings)} readings it holds at {s['holds']}, fails at {s['fails']} "
            f"and is undecided at {s['undecided']}"
            + (f" (invalid at {s['invalid']})" if s["invalid"] != "0" else "") + ".")
        flips = []
        for p in range(1, len(readings)):
            if readings[p]["changes"] != "1" or by_point[(str(p), claim)] == row["verdict"]:
                continue
            changed = [k for k in keys if readings[p][k] != reference[k]]
            other = rows_by_point[(str(p), claim)]
            # Holm's threshold of a claim depends on how many others are
            # decided: a choice can move a verdict without moving its numbers.
            through_holm = (other["p_value"] == row["p_value"]
                            and other["estimate"] == row["estimate"])
            flips.append(f"{' & '.join(f'`{k}={readings[p][k]}`' for k in changed)} "
                         f"({other['verdict']}"
                         + (", through Holm's correction only: its own numbers are the "
                            "specification's, but more of the other claims are decided"
                            if through_holm else
                            f": {interval(other)}") + ")")
        if flips:
            add("One choice alone changes its verdict: " + "; ".join(flips) + ".")
        else:
            add("No single choice changes its verdict.")
        if holding and row["verdict"] != "holds":
            nearest = min(holding, key=lambda p: (int(readings[p]["changes"]), p))
            add(f"The nearest reading where it holds changes {readings[nearest]['changes']} "
                f"choice(s): {changed_text(readings[nearest], reference, keys)} "
                f"({interval(rows_by_point[(str(nearest), claim)])}).")
        elif not holding:
            add("It holds at no reading.")
        add("")
    add("## Together")
    add("")
    all_hold = [p for p in range(len(readings))
                if all(by_point[(str(p), c)] == "holds" for c in claims)]
    if all_hold:
        nearest = min(all_hold, key=lambda p: (int(readings[p]["changes"]), p))
        add(f"The nearest reading under which every published conclusion holds changes "
            f"{readings[nearest]['changes']} choice(s): "
            f"{changed_text(readings[nearest], reference, keys)}.")
    else:
        most = max(int(r["holds"]) for r in readings)
        best = [p for p in range(len(readings)) if int(readings[p]["holds"]) == most]
        add(f"**No reading makes the published conclusions hold together.** At most {most} of "
            f"the {len(claims)} hold at once, at {len(best)} of the {len(readings)} readings; the nearest "
            f"of them changes {min(int(readings[p]['changes']) for p in best)} choice(s): "
            f"{changed_text(readings[min(best, key=lambda p: (int(readings[p]['changes']), p))], reference, keys)}.")
        contradicted = [c for c in claims if sensitivity[c]["fails"] == str(len(readings))]
        never = [c for c in claims if sensitivity[c]["holds"] == "0" and c not in contradicted]
        if contradicted:
            add("")
            add("Claims that **fail at every reading**: " + ", ".join(contradicted) + ". No "
                "combination of the choices varied here makes them true under this model: "
                "their interval lies on the wrong side at every reading.")
        if never:
            add("")
            add("Claims that hold at no reading but are not contradicted at every one: "
                + ", ".join(never) + ".")
    add("")
    with open(out_md, "w") as f:
        f.write("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
