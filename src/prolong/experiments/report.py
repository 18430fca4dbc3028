"""The side-by-side reproduction report: report.md and a self-contained report.html."""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Sequence
from pathlib import Path

from prolong._io import write_text
from prolong.experiments.base import Comparison
from prolong.experiments.registry import Outcome

__all__ = ["write_reports"]


def _num(v: float | None) -> str:
    if v is None:
        return "—"
    if v == 0:
        return "0"
    if not math.isfinite(v):
        return str(v)
    return f"{v:.4g}" if 1e-3 <= abs(v) < 1e5 else f"{v:.3e}"


def _rel(c: Comparison) -> str:
    d = c.relative_difference
    return "—" if math.isnan(d) else f"{100 * d:+.1f}%"


def _slug(heading: str) -> str:
    """The anchor GitHub and most Markdown renderers give a heading."""
    keep = "".join(ch for ch in heading.lower() if ch.isalnum() or ch in " -_")
    return keep.replace(" ", "-")


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _md_item(o: Outcome) -> list[str]:
    r = o.result
    lines = [
        f"## {r.id}: {r.title}",
        "",
        f"Dissertation §{r.section}. Ran in {o.seconds:.1f} s"
        + (" (quick settings)." if r.quick else "."),
        "",
    ]
    for f in o.files:
        if f.suffix == ".png":
            lines += [f"![{r.id}]({f.name})", ""]
    if r.comparisons:
        lines += [
            "| quantity | dissertation | prolong | unit | difference | where | note |",
            "|---|---|---|---|---|---|---|",
        ]
        for c in r.comparisons:
            lines.append(
                f"| {_cell(c.quantity)} | {_num(c.printed)} | {_num(c.ours)} | "
                f"{_cell(c.unit)} | {_rel(c)} | {_cell(c.source)} | {_cell(c.note)} |"
            )
        lines.append("")
    if r.notes:
        lines += [r.notes, ""]
    data = [f.name for f in o.files if f.suffix == ".csv"]
    if data:
        lines += ["Data: " + ", ".join(f"[{d}]({d})" for d in data), ""]
    return lines


def _html_item(o: Outcome) -> str:
    r = o.result
    parts = [
        f'<section id="{_slug(r.id + ": " + r.title)}"><h2>{html.escape(r.id)}: '
        f"{html.escape(r.title)}</h2>",
        f"<p>Dissertation §{html.escape(r.section)}. Ran in {o.seconds:.1f} s"
        + (" (quick settings)" if r.quick else "")
        + ".</p>",
    ]
    for f in o.files:
        if f.suffix == ".png":
            data = base64.b64encode(f.read_bytes()).decode("ascii")
            parts.append(f'<img alt="{html.escape(r.id)}" src="data:image/png;base64,{data}">')
    if r.comparisons:
        rows = "".join(
            f"<tr><td>{html.escape(c.quantity)}</td><td>{_num(c.printed)}</td>"
            f"<td>{_num(c.ours)}</td><td>{html.escape(c.unit)}</td><td>{_rel(c)}</td>"
            f"<td>{html.escape(c.source)}</td><td>{html.escape(c.note)}</td></tr>"
            for c in r.comparisons
        )
        parts.append(
            "<table><tr><th>quantity</th><th>dissertation</th><th>prolong</th>"
            "<th>unit</th><th>difference</th><th>where</th><th>note</th></tr>"
            f"{rows}</table>"
        )
    if r.notes:
        parts.append(f"<p>{html.escape(r.notes)}</p>")
    return "".join(parts) + "</section>"


_CSS = (
    "body{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}"
    "table{border-collapse:collapse;margin:1em 0;font-size:90%}"
    "td,th{border:1px solid #ccc;padding:3px 6px;text-align:left}"
    "img{max-width:100%;border:1px solid #eee}section{margin-bottom:3em}"
)


def write_reports(
    outcomes: Sequence[Outcome],
    outdir: Path,
    *,
    quick: bool,
    seconds: float,
    complete: bool = True,
) -> list[Path]:
    """Write ``report.md`` and ``report.html`` (figures embedded) into ``outdir``;
    ``complete=False`` labels them as the partial report of an interrupted run."""
    head = [
        "# prolong: reproduction of Chapters 6 and 7",
        "",
        *(
            []
            if complete
            else ["**PARTIAL: the run was interrupted; only the items below finished.**", ""]
        ),
        f"{len(outcomes)} items in {seconds:.0f} s"
        + (" with `--quick` settings (shorter runs, fewer samples)." if quick else "."),
        "Each item: prolong's figure, prolong's numbers beside the dissertation's printed "
        "ones (with their section), the relative difference, and why they differ.",
        "",
    ]
    toc = [
        f"- [{o.result.id}: {o.result.title}](#{_slug(o.result.id + ': ' + o.result.title)})"
        for o in outcomes
    ]
    md = head + toc + [""]
    for o in outcomes:
        md += _md_item(o)
    body = "".join(_html_item(o) for o in outcomes)
    links = "".join(
        f'<li><a href="#{_slug(o.result.id + ": " + o.result.title)}">'
        f"{html.escape(o.result.id)}: {html.escape(o.result.title)}</a></li>"
        for o in outcomes
    )
    body = f"<ul>{links}</ul>{body}"
    page = (
        f"<!doctype html><html><head><meta charset='utf-8'><title>prolong reproduction"
        f"</title><style>{_CSS}</style></head><body><h1>prolong: reproduction of Chapters "
        f"6 and 7</h1>{'' if complete else '<p><strong>PARTIAL: the run was interrupted; '}"
        f"{'' if complete else 'only the items below finished.</strong></p>'}"
        f"<p>{html.escape(head[2 if complete else 4])}</p>{body}</body></html>"
    )
    md_text = "\n".join(md)
    return [
        write_text(outdir / "report.md", md_text),
        write_text(outdir / "report.html", page),
    ]
