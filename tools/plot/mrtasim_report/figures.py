"""The figures (PNG and SVG) of a result or sweep directory.

matplotlib and numpy are imported where they are used: cli.run() checks
that they are available first, with a message that says how to get them."""

import math
import os

from .errors import ReportError
from .files import atomic_write
from .layout import MAX_PANELS
from .result import PRIORITIES, PRIORITY_NAMES

# Fixed colours for the known allocators, so that a name has the same colour
# in every figure and every report; other names take the remaining ones.
KNOWN_COLOURS = {
    "local": "#4c72b0",
    "auction": "#dd8452",
    "pauction": "#55a868",
    "central": "#c44e52",
    "dqn": "#8172b3",
}
SPARE_COLOURS = ("#937860", "#da8bc3", "#8c8c8c", "#ccb974", "#64b5cd", "#1f77b4",
                 "#ff7f0e", "#2ca02c", "#d62728", "#9467bd")
DIRECTORY_COLOURS = ("#4c72b0", "#dd8452")


class Figures:
    """Draws the figures; each is saved as STEM.png and STEM.svg."""

    def __init__(self, out_dir, plt):
        self.out_dir = out_dir
        self.plt = plt
        self.written = []    # (stem, title, caption)
        self.colours = {}

    def colour(self, name):
        if name not in self.colours:
            if name in KNOWN_COLOURS:
                self.colours[name] = KNOWN_COLOURS[name]
            else:
                used = set(self.colours.values())
                spare = [c for c in SPARE_COLOURS if c not in used]
                self.colours[name] = spare[0] if spare else SPARE_COLOURS[
                    len(self.colours) % len(SPARE_COLOURS)]
        return self.colours[name]

    def save(self, fig, stem, title, caption):
        for ext in ("png", "svg"):
            path = os.path.join(self.out_dir, f"{stem}.{ext}")
            if ext == "png":
                meta = {"Software": None}
                kwargs = {"dpi": 120}
            else:
                meta = {"Date": None, "Creator": None}
                kwargs = {}
            try:
                atomic_write(path, lambda f: fig.savefig(f, format=ext, metadata=meta,
                                                         **kwargs))
            except OSError as e:
                raise ReportError(f"{path}: cannot write: {e}")
        self.plt.close(fig)
        self.written.append((stem, title, caption))

    # -- helpers

    def two_panels(self, figsize, sharey):
        """A figure with two panels side by side and a strip below them for
        a shared legend (constrained layout keeps them apart)."""
        fig = self.plt.figure(figsize=figsize, layout="constrained")
        grid = fig.add_gridspec(2, 2, height_ratios=(1, 0.07))
        left = fig.add_subplot(grid[0, 0])
        right = fig.add_subplot(grid[0, 1], sharey=left if sharey else None)
        strip = fig.add_subplot(grid[1, :])
        strip.axis("off")
        return fig, (left, right), strip

    def grouped_bars(self, ax, groups, series):
        """groups: x tick labels; series: [(label, colour, [Value or None])]."""
        import numpy as np
        n = max(len(series), 1)
        width = 0.8 / n
        x = np.arange(len(groups), dtype=float)
        any_ci = False
        for i, (label, colour, values) in enumerate(series):
            positions = x - 0.4 + width * (i + 0.5)
            means = [v.mean if v is not None else np.nan for v in values]
            ax.bar(positions, means, width * 0.92, label=label, color=colour,
                          edgecolor="white", linewidth=0.5, zorder=2)
            lows = [max(v.mean - v.low, 0) if v is not None and v.has_ci else 0 for v in values]
            highs = [max(v.high - v.mean, 0) if v is not None and v.has_ci else 0
                     for v in values]
            with_ci = [v is not None and v.has_ci for v in values]
            if any(with_ci):
                any_ci = True
                idx = [j for j, c in enumerate(with_ci) if c]
                ax.errorbar(positions[idx], np.array(means)[idx],
                            yerr=[np.array(lows)[idx], np.array(highs)[idx]], fmt="none",
                            ecolor="#222222", elinewidth=1, capsize=3, zorder=3)
            labels = ["" if v is None else format_mean(v) for v in values]
            tops = [(v.high if v is not None and v.has_ci else (v.mean if v else 0))
                    for v in values]
            for pos, top, text in zip(positions, tops, labels):
                if text:
                    ax.annotate(text, (pos, top), xytext=(0, 2), textcoords="offset points",
                                ha="center", va="bottom", fontsize=7, color="#333333")
        ax.set_xticks(x)
        ax.set_xticklabels(groups)
        ax.grid(axis="y", color="#dddddd", zorder=0)
        ax.set_axisbelow(True)
        ax.margins(y=0.12)
        ax.set_ylim(bottom=0)
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
        return any_ci

    def subtitle(self, result):
        warmup = result.warmup
        cycles = result.meta.get("cycles")
        window = ""
        if warmup is not None and isinstance(cycles, (int, float)):
            window = f"window cycles {int(warmup)}..{int(cycles) - 1}"
        runs = (f"mean of {result.runs} runs, whiskers: 95 % CI" if result.replicated
                else "one run")
        return ", ".join(x for x in (window, runs) if x)

    # -- the figures

    def per_priority(self, result, kind):
        plt = self.plt
        fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
        series = [(name, self.colour(name),
                   [result.values[name][f"{kind}_{p}"] for p in PRIORITIES])
                  for name in result.allocators]
        self.grouped_bars(ax, [PRIORITY_NAMES[p] for p in PRIORITIES], series)
        ax.set_ylabel(f"tasks {kind} in the window")
        ax.set_title(f"{result.scenario}: tasks {kind} per priority\n"
                     f"({self.subtitle(result)})", fontsize=11)
        ax.legend(title="allocator", fontsize=8, title_fontsize=8, ncols=min(
            len(series), 5), loc="upper center", bbox_to_anchor=(0.5, -0.1), frameon=False)
        self.save(fig, kind, f"Tasks {kind} per priority",
                  f"Tasks {kind} in the measurement window, per priority (1 is the highest) "
                  f"and allocator" + (", mean over the runs with 95 % confidence intervals."
                                      if result.replicated else ", one run."))

    def load(self, result):
        import numpy as np
        from matplotlib.patches import Patch
        fig, axes, strip = self.two_panels((9, 4.8), sharey=True)
        names = result.allocators
        x = np.arange(len(names), dtype=float)
        top = 0.0
        for ax, resource, title in zip(axes, ("cpu", "mem"), ("CPU", "memory")):
            payload = [result.values[n][f"{resource}_payload"] for n in names]
            overhead = [result.values[n][f"{resource}_overhead"] for n in names]
            colours = [self.colour(n) for n in names]
            p = np.array([v.mean for v in payload])
            o = np.array([v.mean for v in overhead])
            ax.bar(x, p, 0.6, color=colours, edgecolor="white", zorder=2)
            ax.bar(x, o, 0.6, bottom=p, color=colours, alpha=0.45, hatch="///",
                   edgecolor="white", zorder=2)
            for i, (pv, ov) in enumerate(zip(payload, overhead)):
                upper = pv.mean + ov.mean
                if pv.has_ci:
                    ax.errorbar(x[i] - 0.08, pv.mean, yerr=[[max(pv.mean - pv.low, 0)],
                                                            [max(pv.high - pv.mean, 0)]],
                                fmt="none", ecolor="#222222", capsize=3, zorder=3)
                if ov.has_ci and ov.mean > 0:
                    ax.errorbar(x[i] + 0.08, upper, yerr=[[max(ov.mean - ov.low, 0)],
                                                          [max(ov.high - ov.mean, 0)]],
                                fmt="none", ecolor="#555555", capsize=3, zorder=3)
                    upper = max(upper, pv.mean + ov.high)
                text = f"{pv.mean:.1f}" + (f"\n+{ov.mean:.1f}" if ov.mean > 0 else "")
                ax.annotate(text, (x[i], upper), xytext=(0, 2), textcoords="offset points",
                            ha="center", va="bottom", fontsize=7, color="#333333")
                top = max(top, upper)
            ax.set_xticks(x)
            ax.set_xticklabels(names, rotation=20 if len(names) > 4 else 0)
            ax.set_title(title, fontsize=10)
            ax.grid(axis="y", color="#dddddd", zorder=0)
            ax.set_axisbelow(True)
            for side in ("top", "right"):
                ax.spines[side].set_visible(False)
        axes[0].set_ylabel("load of the average robot (% of its capacity)")
        axes[0].set_ylim(0, max(100.0, top * 1.15))
        strip.legend(handles=[Patch(facecolor="#888888", label="payload (running tasks)"),
                              Patch(facecolor="#888888", alpha=0.45, hatch="///",
                                    label="transfer overhead (resources reserved for "
                                          "incoming transfers)")],
                     loc="center", ncols=2, fontsize=8, frameon=False)
        axes[1].tick_params(labelleft=False)
        fig.suptitle(f"{result.scenario}: average load of a robot\n({self.subtitle(result)})",
                     fontsize=11)
        self.save(fig, "load", "Average load of a robot",
                  "Load of the average robot over the window in % of its capacity, CPU and "
                  "memory: payload of running tasks (solid) and overhead of resources reserved "
                  "for incoming transfers (hatched) stacked on it"
                  + ("; whiskers are the 95 % confidence intervals of each part."
                     if result.replicated else "."))

    def shade_warmup(self, ax, result):
        if result.warmup:
            ax.axvspan(0, result.warmup, color="#eeeeee", zorder=0, lw=0)

    def transfers_over_time(self, result, bin_size):
        import numpy as np
        plt = self.plt
        fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True, layout="constrained")
        active = [n for n in result.cycles
                  if result.cycles[n]["transfers_succeeded"].sum() > 0
                  or result.cycles[n]["transfers_failed"].sum() > 0]
        silent = [n for n in result.cycles if n not in active]
        for ax, column, title in zip(axes, ("transfers_succeeded", "transfers_failed"),
                                     ("successful transfer requests",
                                      "failed transfer requests")):
            self.shade_warmup(ax, result)
            for name in active:
                s = result.cycles[name]
                bins = np.floor(s["cycle"] / bin_size)
                keys = np.unique(bins)
                means = np.array([s[column][bins == k].mean() for k in keys])
                centres = np.array([s["cycle"][bins == k].mean() for k in keys])
                ax.plot(centres, means, drawstyle="default", marker="o", markersize=2.5,
                        lw=1.4, color=self.colour(name), label=name)
            for name in silent if active else ():
                ax.plot([], [], lw=1.4, ls=":", color=self.colour(name),
                        label=f"{name}: no requests")
            if not active:
                ax.text(0.5, 0.5, "no transfer requests in this run", ha="center",
                        va="center", transform=ax.transAxes, color="#666666")
            ax.set_ylabel("requests per cycle")
            ax.set_title(title, fontsize=10, loc="left")
            ax.set_ylim(bottom=0)
            ax.grid(color="#e5e5e5")
            for side in ("top", "right"):
                ax.spines[side].set_visible(False)
        axes[-1].set_xlabel(f"cycle (mean per cycle over {bin_size}-cycle bins"
                            + (", and over the runs" if self._multi_run(result) else "")
                            + "; grey: warm-up)")
        if active:
            axes[0].legend(title="allocator", fontsize=8, title_fontsize=8, loc="upper left",
                           bbox_to_anchor=(1.0, 1.0), frameon=False)
        fig.suptitle(f"{result.scenario}: transfer requests over time", fontsize=11)
        self.save(fig, "transfers_time", "Transfer requests over time",
                  f"Successful (top) and failed (bottom) transfer requests per cycle, "
                  f"averaged over {bin_size}-cycle bins, per allocator"
                  + (" that made any" if silent else "") + ". The grey band is the warm-up, "
                  "outside the measurement window." + self._runs_note(result))

    @classmethod
    def _runs_note(cls, result):
        if not cls._multi_run(result):
            return ""
        runs = max(s["runs"] for s in result.cycles.values())
        return (f" Cycle by cycle, the mean over the {runs} runs in "
                f"{os.path.basename(result.cycles_path)}.")

    @staticmethod
    def _multi_run(result):
        return any(s["runs"] > 1 for s in result.cycles.values())

    def learning(self, result, window):
        plt = self.plt
        fig, ax = plt.subplots(figsize=(9, 4.8), layout="constrained")
        self.shade_warmup(ax, result)
        reference = None
        for name, s in result.cycles.items():
            y = s["completed"]
            w = max(1, min(window, len(y)))
            smooth = trailing_mean(y, w)
            lw = 2.2 if "dqn" in name.lower() else 1.4
            ax.plot(s["cycle"], smooth, lw=lw, color=self.colour(name), label=name, zorder=3)
            if reference is None and "arrived" in s:
                reference = (s["cycle"], trailing_mean(s["arrived"], w))
        if reference is not None:
            ax.plot(*reference, lw=1, ls="--", color="#777777", label="arrived", zorder=2)
        w = max(1, min(window, max(len(s["completed"]) for s in result.cycles.values())))
        ax.set_xlabel("cycle (grey: warm-up)")
        ax.set_ylabel(f"tasks completed per cycle\n(trailing mean of {w} cycles)")
        ax.set_ylim(bottom=0)
        ax.grid(color="#e5e5e5")
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
        ax.legend(title="allocator", fontsize=8, title_fontsize=8, loc="upper left",
                  bbox_to_anchor=(1.0, 1.0), frameon=False)
        ax.set_title(f"{result.scenario}: learning curve (completions per cycle)"
                     + (", mean over the runs" if self._multi_run(result) else ""),
                     fontsize=11)
        self.save(fig, "learning", "Learning curve",
                  f"Tasks completed per cycle (all priorities), trailing mean over {w} cycles, "
                  "per allocator; the dashed line is the arrivals, the same for every "
                  "allocator. A learning allocator (dqn) should rise over the run; the fixed "
                  "rules stay level." + self._runs_note(result))

    def compare_transfers(self, first, second):
        names = list(first.allocators) + [n for n in second.allocators
                                          if n not in first.allocators]
        labels = [first.label(), second.label()]
        if labels[0] == labels[1]:
            labels = [f"{labels[0]} [{os.path.basename(os.path.normpath(r.directory))}]"
                      for r in (first, second)]
        fig, axes, strip = self.two_panels((10, 4.8), sharey=False)
        for ax, metric, title in zip(axes, ("transfers_succeeded", "transfers_failed"),
                                     ("succeeded", "failed")):
            series = []
            for i, result in enumerate((first, second)):
                series.append((labels[i], DIRECTORY_COLOURS[i],
                               [result.values[n][metric] if n in result.values else None
                                for n in names]))
            self.grouped_bars(ax, names, series)
            ax.set_title(f"transfer requests {title}", fontsize=10)
            if len(names) > 4:
                ax.tick_params(axis="x", labelrotation=20)
        axes[0].set_ylabel("transfer requests in the window")
        handles, legend_labels = axes[0].get_legend_handles_labels()
        strip.legend(handles, legend_labels, loc="center", ncols=2, fontsize=8, frameon=False,
                     title="result directory", title_fontsize=8)
        ci = first.replicated or second.replicated
        fig.suptitle(f"Transfers by range: {labels[0]} vs {labels[1]}"
                     + ("\n(mean over the runs, whiskers: 95 % CI)" if ci else ""), fontsize=11)
        self.save(fig, "compare_transfers", "Transfers by range",
                  f"Transfer requests that succeeded (left) and failed (right) in the window, "
                  f"per allocator, for {labels[0]} and {labels[1]}"
                  + (", mean over the runs with 95 % confidence intervals." if ci else "."))

    def sweep_metric(self, sweep, layout, metric, label):
        """One metric of a sweep against the x key: a line per allocator (the
        means) with its 95 % confidence band, one panel per combination of
        the other keys."""
        import numpy as np
        from matplotlib.lines import Line2D
        from matplotlib.ticker import NullFormatter, NullLocator
        plt = self.plt
        count = len(layout.panels)
        ncols = {1: 1, 2: 2, 4: 2}.get(count, 3 if count <= 9 else 4)
        nrows = math.ceil(count / ncols)
        if count == 1:
            figsize = (8, 4.8)
        else:
            figsize = (3.5 * ncols + 0.6, 2.7 * nrows + 1.3)
        fig = plt.figure(figsize=figsize, layout="constrained")
        grid = fig.add_gridspec(nrows + 1, ncols, height_ratios=[1] * nrows + [0.09 * (
            1 if count == 1 else 1.5)])
        axes = []
        for i in range(count):
            share = axes[0] if axes else None
            axes.append(fig.add_subplot(grid[i // ncols, i % ncols], sharex=share,
                                        sharey=share))
        strip = fig.add_subplot(grid[nrows, :])
        strip.axis("off")
        xi = layout.xi
        any_data = False
        for ax, (title, members) in zip(axes, layout.panels):
            xs = np.array([layout.position[sweep.points[p][xi]] for p in members])
            drawn = False
            for name in sweep.allocators:
                colour = self.colour(name)
                values = [sweep.values.get((p, name, metric)) for p in members]
                means = np.array([v.mean if v is not None else np.nan for v in values])
                lows = np.array([v.low if v is not None and v.has_ci else np.nan
                                 for v in values])
                highs = np.array([v.high if v is not None and v.has_ci else np.nan
                                  for v in values])
                if np.isnan(means).all():
                    continue
                drawn = True
                ax.fill_between(xs, lows, highs, color=colour, alpha=0.2, lw=0, zorder=2)
                # A band point with no band neighbour would be a zero-width
                # band: a whisker instead.
                has = ~np.isnan(lows)
                alone = has & ~np.concatenate(([False], has[:-1])) \
                    & ~np.concatenate((has[1:], [False]))
                if alone.any():
                    ax.errorbar(xs[alone], means[alone],
                                yerr=[np.maximum(means[alone] - lows[alone], 0),
                                      np.maximum(highs[alone] - means[alone], 0)],
                                fmt="none", ecolor=colour, elinewidth=1, capsize=3,
                                alpha=0.6, zorder=2)
                ax.plot(xs, means, lw=1.5, color=colour, zorder=3, clip_on=False)
                full = np.array([v is not None and v.n >= sweep.replications for v in values])
                part = np.array([v is not None and v.n < sweep.replications for v in values])
                if full.any():
                    ax.plot(xs[full], means[full], ls="none", marker="o", markersize=4,
                            color=colour, zorder=4, clip_on=False)
                if part.any():
                    ax.plot(xs[part], means[part], ls="none", marker="o", markersize=4.5,
                            markerfacecolor="white", markeredgecolor=colour, zorder=4,
                            clip_on=False)
            if not drawn:
                ax.text(0.5, 0.5, "no finished run", ha="center", va="center",
                        transform=ax.transAxes, color="#666666")
            any_data = any_data or drawn
            if title:
                ax.set_title(title, fontsize=9)
            ax.grid(color="#e5e5e5", zorder=0)
            ax.set_axisbelow(True)
            for side in ("top", "right"):
                ax.spines[side].set_visible(False)
        first = axes[0]
        if layout.log:
            first.set_xscale("log")
        if layout.ticks is not None:
            positions, labels = layout.ticks
            first.set_xticks(positions, labels)
            if layout.log:
                first.xaxis.set_minor_locator(NullLocator())
                first.xaxis.set_minor_formatter(NullFormatter())
        if not layout.numeric:
            first.set_xlim(-0.5, len(layout.x_values) - 0.5)
        if any_data:
            first.set_ylim(bottom=0)
        # Rotated tick labels when, side by side, they would not fit.
        rotate = layout.ticks is not None and sum(
            max(len(part) for part in t.split("\n")) + 2
            for t in layout.ticks[1]) > (70 if count == 1 else 28)
        for i, ax in enumerate(axes):
            bottom = i + ncols >= count    # no panel below this one
            ax.tick_params(labelbottom=bottom, labelleft=i % ncols == 0)
            if bottom:
                ax.set_xlabel(layout.x_label())
                if rotate:
                    ax.tick_params(axis="x", labelrotation=30)
            if i % ncols == 0:
                ax.set_ylabel(label, fontsize=8 if count > 1 else 9)
        handles = [Line2D([], [], color=self.colour(n), lw=1.5, marker="o", markersize=4,
                          label=n) for n in sweep.allocators]
        strip.legend(handles=handles, loc="center", ncols=min(len(handles), 6), fontsize=8,
                     frameon=False, title="allocator", title_fontsize=8)
        subtitle = [f"mean of {sweep.replications} runs per point, band: 95 % CI"]
        if layout.fixed:
            subtitle.append(", ".join(f"{k}={v}" for k, v in layout.fixed))
        if layout.left_out:
            subtitle.append(f"first {MAX_PANELS} of {MAX_PANELS + layout.left_out} panels")
        fig.suptitle(f"{sweep.scenario}: {label}\n({'; '.join(subtitle)})", fontsize=11)
        title = label[0].upper() + label[1:]
        caption = (f"{title} against {layout.x}"
                   + (f" (with {', '.join(layout.zipped)}, which vary with it)"
                      if layout.zipped else "")
                   + f", one line per allocator: the mean over the {sweep.replications} "
                   "replications of each point, shaded: its 95 % confidence interval")
        if layout.panel_keys:
            caption += (f"; one panel per value of {', '.join(layout.panel_keys)}"
                        + (f" (the first {MAX_PANELS}; {layout.left_out} left out)"
                           if layout.left_out else ""))
        if layout.log:
            caption += f"; {layout.x} on a log scale"
        caption += (". A point with no finished run is left out (a gap in the line); a "
                    "hollow marker has fewer finished runs than replications (with one, no "
                    "band).")
        self.save(fig, f"sweep_{metric}", title, caption)


def format_mean(v):
    """A bar's label: a whole count as is, a mean with one decimal."""
    if not v.has_ci and float(v.mean).is_integer():
        return f"{v.mean:.0f}"
    return f"{v.mean:.1f}"


def trailing_mean(y, window):
    """Mean of the last `window` values (fewer at the start)."""
    import numpy as np
    c = np.cumsum(np.concatenate(([0.0], y)))
    idx = np.arange(1, len(y) + 1)
    start = np.maximum(idx - window, 0)
    return (c[idx] - c[start]) / (idx - start)
