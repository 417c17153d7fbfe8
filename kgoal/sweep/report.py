"""`DIR/report.html`: one self-contained page a person would rather look at than read.

The plots are drawn with matplotlib into PNGs embedded as data URIs, so the page can be mailed
or attached to an issue as it is. The variants the failure table links to are written beside
it as Turtle, drawn again from their seed (they are not kept for every variant).
"""

from __future__ import annotations

import base64
import html
import io
from collections import defaultdict
from pathlib import Path

from kgoal.model.files import write_text_atomically
from kgoal.model.knowledge import short
from kgoal.sweep.episode import SweepContext, drawn_variant, load_context
from kgoal.sweep.results import Summary

REPORT_FILE = "report.html"
VARIANTS_FOLDER = "variants"
SUCCESS, FAILURE = "#2e8b57", "#c0392b"
QUANTITY_PLOTS = 24  # at most this many "success over a quantity" panels
BINS = 5


def write_report(folder: Path, context: SweepContext, results: list[dict], summary: Summary,
                 wall: float, workers: str) -> Path:
    links = _variant_files(folder, context, summary)
    plots = [("Outcomes", _outcomes(summary)), ("Distance to the goal at the end", _gaps(results)),
             ("Where the entities started (on their supports)", _map(results)),
             ("Success over each varied quantity", _quantities(results)),
             ("Simulated seconds per skill", _skill_times(results))]
    sections = "".join(f'<section><h2>{html.escape(title)}</h2><img class="plot" alt="{html.escape(title)}" '
                       f'src="data:image/png;base64,{png}"></section>' for title, png in plots if png)
    page = _PAGE.format(title=html.escape(f"kgoal sweep of {Path(context.goal[0]).name}"),
                        headline=html.escape(summary.lines()[0]),
                        facts=_facts(context, summary, wall, workers),
                        causes=_cause_table(summary, links), sections=sections)
    path = folder / REPORT_FILE
    write_text_atomically(path, page)
    return path


def _facts(context: SweepContext, summary: Summary, wall: float, workers: str) -> str:
    source = context.environment[0] if context.environment else "recorded states"
    rows = [("goal", context.goal[0]), ("environment", source), ("mode", context.mode.value),
            ("seed", str(context.seed)), ("episodes", str(summary.total)),
            ("outcomes", ", ".join(f"{n} {s}" for s, n in sorted(summary.statuses.items()))),
            ("liquid lost", f"{summary.litres_lost} L in {summary.episodes_losing_liquid} episodes "
                            f"({summary.unaccounted} not accounted for by the run)"),
            ("ran on", workers), ("wall time of this run", f"{wall:.1f} s")]
    return "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in rows)


def _cause_table(summary: Summary, links: dict) -> str:
    if not summary.causes:
        return "<p>No failures.</p>"
    rows = []
    for cause, count, worst in summary.causes:
        linked = ", ".join(f'<a href="{html.escape(links[k])}">{html.escape(str(k))}</a>' if k in links
                           else html.escape(str(k)) for k in worst)
        rows.append(f"<tr><td class=n>{count}</td><td class=n>{count / summary.total:.1%}</td>"
                    f"<td>{html.escape(cause)}</td><td>{linked}</td></tr>")
    return ("<table class=causes><tr><th>episodes</th><th>share</th><th>first failure (numbers as #)</th>"
            "<th>worst variants</th></tr>" + "".join(rows) + "</table>")


def _variant_files(folder: Path, context: SweepContext, summary: Summary) -> dict:
    """Turtle files of the variants the failure table links to, drawn again from the seed."""
    loaded = load_context(context)
    if loaded.base is None:
        return {k: k for _, _, worst in summary.causes for k in worst if Path(str(k)).is_file()}
    links = {}
    (folder / VARIANTS_FOLDER).mkdir(exist_ok=True)
    for _, _, worst in summary.causes:
        for index in worst:
            relative = f"{VARIANTS_FOLDER}/{index:05d}.ttl"
            variant = drawn_variant(context, loaded, index)  # redrawn as the episode drew it
            variant.environment.write(folder / relative, loaded.knowledge)
            links[index] = relative
    return links


def _png(figure) -> str:
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=90, bbox_inches="tight")
    plt.close(figure)
    return base64.b64encode(buffer.getvalue()).decode()


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _outcomes(summary: Summary) -> str:
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(6, 0.5 + 0.4 * len(summary.statuses)))
    names = sorted(summary.statuses, key=lambda s: -summary.statuses[s])
    colours = [SUCCESS if s in ("satisfied", "reached", "planned") else FAILURE for s in names]
    axes.barh(names, [summary.statuses[s] for s in names], color=colours)
    axes.invert_yaxis()
    low, high = summary.interval
    axes.set_xlabel(f"episodes (success {summary.rate:.1%}, 95 % interval {low:.1%}–{high:.1%})")
    return _png(figure)


def _gaps(results: list[dict]) -> str | None:
    gaps = [float(r["gap"]) for r in results if r["gap"] is not None and not r["success"]]
    if not gaps:
        return None
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(6, 3))
    axes.hist(gaps, bins=min(30, max(5, len(gaps) // 3)), color=FAILURE)
    axes.set_xlabel("summed distance to the goal of the failed episodes (litres and metres)")
    axes.set_ylabel("episodes")
    return _png(figure)


def _map(results: list[dict]) -> str | None:
    by_support: dict[str, list] = defaultdict(list)
    for result in results:
        for entity, support, x, y in result.get("placed") or ():
            by_support[support].append((short(entity), x, y, result["success"]))
    if not by_support:
        return None
    plt = _pyplot()
    figure, panels = plt.subplots(1, len(by_support), figsize=(5 * len(by_support), 4), squeeze=False)
    markers = "osD^vP*X"
    for axes, (support, points) in zip(panels[0], sorted(by_support.items()), strict=True):
        for i, name in enumerate(sorted({p[0] for p in points})):
            mine = [p for p in points if p[0] == name]
            axes.scatter([p[1] for p in mine], [p[2] for p in mine], marker=markers[i % len(markers)],
                         c=[SUCCESS if p[3] else FAILURE for p in mine], s=22, label=name, alpha=0.75)
        axes.set_title(short(support))
        axes.set_aspect("equal")
        axes.set_xlabel("x (m)")
        axes.set_ylabel("y (m)")
        axes.legend(fontsize="small", loc="upper right")
    figure.suptitle("green: goal reached, red: not reached")
    return _png(figure)


def _quantities(results: list[dict]) -> str | None:
    values: dict[str, list[tuple[float, bool]]] = defaultdict(list)
    for result in results:
        for name, value in (result.get("quantities") or {}).items():
            values[name].append((value, result["success"]))
    varied = [n for n, v in values.items() if len({x for x, _ in v}) > 1][:QUANTITY_PLOTS]
    if not varied:
        return None
    plt = _pyplot()
    columns = min(4, len(varied))
    rows = -(-len(varied) // columns)
    figure, panels = plt.subplots(rows, columns, figsize=(3.2 * columns, 2.4 * rows), squeeze=False)
    for axes, name in zip(panels.flat, varied, strict=False):
        points = sorted(values[name])
        distinct = sorted({x for x, _ in points})
        if len(distinct) <= BINS:  # a few values (open or closed): one point each
            bins = [[p for p in points if p[0] == x] for x in distinct]
        else:
            size = -(-len(points) // BINS)
            bins = [points[i:i + size] for i in range(0, len(points), size)]
        centres = [sum(x for x, _ in b) / len(b) for b in bins]
        rates = [sum(ok for _, ok in b) / len(b) for b in bins]
        axes.plot(centres, rates, marker="o", color=SUCCESS)
        axes.set_ylim(-0.05, 1.05)
        axes.set_title(name, fontsize="small")
    for axes in list(panels.flat)[len(varied):]:
        axes.set_visible(False)
    figure.supylabel("share reaching the goal")
    figure.tight_layout()
    return _png(figure)


def _skill_times(results: list[dict]) -> str | None:
    seconds: dict[str, list[float]] = defaultdict(list)
    for result in results:
        for skill, times in (result.get("skill_seconds") or {}).items():
            seconds[skill].extend(times)
    if not seconds:
        return None
    plt = _pyplot()
    names = sorted(seconds)
    figure, axes = plt.subplots(figsize=(6, 0.6 + 0.5 * len(names)))
    axes.boxplot([seconds[n] for n in names], orientation="horizontal", tick_labels=names)
    axes.set_xlabel("simulated seconds")
    return _png(figure)


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font: 15px/1.45 system-ui, sans-serif; margin: 2em auto; max-width: 70em; color: #222; }}
h1 {{ font-size: 1.5em; }} .headline {{ font-size: 1.25em; font-weight: 600; }}
table {{ border-collapse: collapse; margin: 1em 0; }} th, td {{ padding: .25em .7em; text-align: left;
vertical-align: top; border-bottom: 1px solid #ddd; }} td.n {{ text-align: right; }}
img.plot {{ max-width: 100%; }}
</style></head>
<body data-plots-drawn="0">
<h1>{title}</h1>
<p class="headline">{headline}</p>
<table class="facts">{facts}</table>
<h2>Failures by cause</h2>
{causes}
{sections}
<script>
window.addEventListener("load", function () {{
  var drawn = Array.prototype.filter.call(document.querySelectorAll("img.plot"),
    function (img) {{ return img.complete && img.naturalWidth > 0; }});
  document.body.setAttribute("data-plots-drawn", String(drawn.length));
}});
</script>
</body></html>
"""
