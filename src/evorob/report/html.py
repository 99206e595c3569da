"""``evorob report``: one self-contained HTML page and a Markdown summary.

The report reads run directories and sweep directories only. It groups them
by system; each system's section (see :mod:`evorob.report.sections`) states
the paper's claims and numbers beside ours (mean, spread and 95% confidence
interval over seeds, or the range below 3 seeds), shows the figures that
correspond to the paper's, and says in plain words where we agree and where
we differ (only from the paper's own number of seeds). The report opens with
a table of every system's status: its finished and failed runs, and "failed"
where every run failed (the failed runs and their errors are in its
section). Figures are embedded as base64 PNGs, so the page opens in a browser
without a server.
"""

from __future__ import annotations

import base64
import html
import shutil
from datetime import UTC, datetime
from pathlib import Path

from evorob import __version__
from evorob.errors import EvorobError
from evorob.io import atomic_write_bytes, atomic_write_text
from evorob.report.model import Section

__all__ = ["build_report", "discover"]


def discover(paths: list[Path]) -> dict[str, list[Path]]:
    """Sweep and run directories under ``paths``, grouped by system.

    A sweep directory has ``sweep.json``; a run directory outside any sweep
    has ``run.json``. Raises ``EvorobError`` when nothing is found.
    """
    from evorob.report.sections import read_json_file

    found: dict[str, list[Path]] = {}
    for root in paths:
        root = Path(root)
        if not root.exists():
            raise EvorobError(f"{root}: no such directory")
        candidates = [root, *sorted(p.parent for p in root.rglob("sweep.json"))]
        sweeps = {c for c in candidates if (c / "sweep.json").is_file()}
        for sweep in sorted(sweeps):
            system = read_json_file(sweep / "sweep.json", "system")["system"]
            found.setdefault(system, []).append(sweep)
        runs = (
            [root]
            if (root / "run.json").is_file()
            else sorted(p.parent for p in root.rglob("run.json"))
        )
        for run in runs:
            if any(s in run.parents for s in sweeps):
                continue
            system = read_json_file(run / "run.json", "system")["system"]
            found.setdefault(system, []).append(run)
    if not found:
        raise EvorobError(f"no run or sweep directories under {', '.join(map(str, paths))}")
    return found


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="{html.escape(path.name)}">'


def _html_table(header: list[str], rows: list[list[str]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _md_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c).replace("|", "/") for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _gather_figures(sections: list[Section], fig_dir: Path) -> None:
    """Copy every figure from outside the report folder into ``fig_dir``, uniquely named."""
    used = {p.name for p in fig_dir.glob("*.png")}
    for sec in sections:
        for fig in sec.figures:
            if fig_dir in fig.path.parents:
                continue
            stem = "-".join(fig.path.parts[-4:]).replace(".png", "")
            name, k = f"{stem}.png", 1
            while name in used:
                k += 1
                name = f"{stem}-{k}.png"
            used.add(name)
            target = fig_dir / name
            atomic_write_bytes(target, fig.path.read_bytes())
            fig.path = target


_CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
h1{border-bottom:2px solid #333}h2{margin-top:2em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 8px;
text-align:right}th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}
figure{display:inline-block;margin:1em;vertical-align:top;max-width:520px}
figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:90%;color:#444}
.verdict{background:#f6f8ff;border-left:4px solid #46c;padding:.6em 1em}
.failed{background:#fff4f4;border-left:4px solid #c33;padding:.6em 1em}
"""


def _overview(sections: list[Section]) -> tuple[list[str], list[list[str]]]:
    header = ["system", "finished runs", "failed runs", "status"]
    rows = [[sec.title, str(sec.finished), str(len(sec.failures)), sec.status] for sec in sections]
    return header, rows


def build_report(paths: list[Path], out: Path) -> tuple[Path, Path]:
    """Write ``out/report.html`` and ``out/report.md`` for the runs under ``paths``.

    Returns:
        The HTML and Markdown paths.
    """
    from evorob.report.sections import section_for

    out = Path(out)
    groups = discover([Path(p) for p in paths])
    # Bad input found while the sections are read leaves no report folder behind.
    new = [p for p in (out, *out.parents) if not p.exists()]
    (out / "figures").mkdir(parents=True, exist_ok=True)
    for old in (out / "figures").glob("*.png"):  # the report owns its figures folder
        old.unlink()
    try:
        sections = [
            section_for(system, dirs, out / "figures") for system, dirs in sorted(groups.items())
        ]
    except EvorobError:
        if new:
            shutil.rmtree(new[-1], ignore_errors=True)
        raise
    _gather_figures(sections, out / "figures")
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    title = "evorob: reproduction report"
    parts = [
        f"<!doctype html><html><head><meta charset='utf-8'><title>{title}</title>"
        f"<style>{_CSS}</style></head><body><h1>{title}</h1>",
        f"<p>evorob {__version__}, generated {stamp} from "
        f"{html.escape(', '.join(map(str, paths)))}.</p>",
    ]
    md = [f"# {title}", "", f"evorob {__version__}, generated {stamp}.", ""]
    header, rows = _overview(sections)
    parts.append(_html_table(header, rows))
    md += [_md_table(header, rows), ""]
    for sec in sections:
        parts.append(f"<h2>{html.escape(sec.title)}</h2>")
        md += [f"## {sec.title}", ""]
        if sec.status_line():
            items = "".join(f"<li>{html.escape(line)}</li>" for line in sec.failures)
            cls = "failed" if sec.failures else "note"
            parts.append(
                f"<div class='{cls}'><p>{html.escape(sec.status_line())}</p>"
                + (f"<ul>{items}</ul>" if items else "")
                + "</div>"
            )
            md += [f"**{sec.status_line()}**", ""]
            md += [f"- {line}" for line in sec.failures] + ([""] if sec.failures else [])
        for p in sec.paragraphs:
            parts.append(f"<p>{html.escape(p)}</p>")
            md += [p, ""]
        for header, rows in sec.tables:
            parts.append(_html_table(header, rows))
            md += [_md_table(header, rows), ""]
        for fig in sec.figures:
            parts.append(
                f"<figure>{_img(fig.path)}<figcaption>{html.escape(fig.caption)}</figcaption></figure>"
            )
            md += [f"![{fig.caption}]({fig.path.relative_to(out).as_posix()})", ""]
        if sec.verdict:
            parts.append(f"<p class='verdict'>{html.escape(sec.verdict)}</p>")
            md += [f"**Agreement with the paper.** {sec.verdict}", ""]
    parts.append("</body></html>")
    html_path, md_path = out / "report.html", out / "report.md"
    atomic_write_text(html_path, "\n".join(parts))
    atomic_write_text(md_path, "\n".join(md).rstrip("\n") + "\n")
    return html_path, md_path
