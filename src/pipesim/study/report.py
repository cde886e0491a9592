"""``report.md`` and ``report.html`` of a reproduction: runs, claims table, open question, where the
MuJoCo runs sit in the operating envelope (:func:`envelope_markdown`, read from the shipped table), figures.

:func:`write_report` takes the :class:`~pipesim.study.claims.Study` just computed, the figure paths and
the run log, and writes both files into the output folder. The HTML embeds every figure as a
base64 PNG, so it is one self-contained file.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
from pathlib import Path
from typing import Mapping, Sequence

from pipesim.study.claims import CLAIMS, COLUMNS, ClaimRow, Study, evaluate_claims, open_question_rows
from pipesim.study.figure_registry import FIGURES, paper_reference

__all__ = ["write_report", "claims_markdown", "envelope_markdown", "RunRecord", "PAPER_SCENARIOS", "own_claims"]

#: The scenarios the paper's claims read; a study with none of them gets its own title and no claims table.
PAPER_SCENARIOS = ("matlab_study", "adams_study", "fluid_vs_empty")


class RunRecord:
    """What happened to one run: id, scenario, description, status, horizon reached, wall time, error
    text, and ``cpu``: the CPU time [s] of the process that computed it (None if not measured; on a
    shared machine the wall time also counts the other users' turns)."""

    def __init__(self, scenario: str, run_id: str, short: str, status: str, t_reached: float | None,
                 wall: float, message: str = "", summary: str = "", cpu: float | None = None):
        self.scenario, self.run_id, self.short = scenario, run_id, short
        self.status, self.t_reached, self.wall, self.message, self.summary = status, t_reached, wall, message, summary
        self.cpu = cpu


def _md_escape(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def claims_markdown(rows: Sequence[ClaimRow], *, smoke: bool = False) -> str:
    """The claims table as GitHub markdown; ``smoke`` (a ``--quick`` run): verdicts marked as a smoke
    check and not bold, since short horizons do not decide the paper's claims."""
    head = ["#", "claim", "where", "paper", *COLUMNS, "smoke-check verdict" if smoke else "verdict", "why",
            "depends on (values the paper does not give)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for k, r in enumerate(rows, 1):
        verdict = f"({r.verdict}, smoke check)" if smoke else f"**{r.verdict}**"
        cells = [str(k), r.claim, r.source, r.paper_value, *r.values, verdict, r.why, r.depends]
        lines.append("| " + " | ".join(_md_escape(c) for c in cells) + " |")
    return "\n".join(lines)


def _open_question_md(study: Study) -> str:
    rows = open_question_rows(study)
    out = ["| FL internal model | RMS phi error, Eq. 60 drag | RMS phi error, no drag | share of the drag |",
           "|---|---|---|---|"]
    for r in rows:
        out.append("| " + " | ".join(_md_escape(c) for c in r) + " |")
    return "\n".join(out)


def _runs_md(records: Sequence[RunRecord]) -> str:
    out = ["| scenario | run | what | status | t reached [s] | wall [s] | summary or error |", "|---|---|---|---|---|---|---|"]
    for r in records:
        t = "" if r.t_reached is None else f"{r.t_reached:.4g}"
        out.append("| " + " | ".join(_md_escape(c) for c in (r.scenario, r.run_id, r.short, r.status, t,
                                                              f"{r.wall:.2f}", r.message or r.summary)) + " |")
    return "\n".join(out)


def envelope_markdown(study: Study, rows: Sequence[dict] | None = None) -> str:
    """Where each recorded MuJoCo run of ``study`` sits in the shipped operating envelope
    (:mod:`pipesim.study.envelope_sites`; ``rows``: the envelope table, default the shipped one).
    Nothing is simulated: the runs' recorded ``phi_dot``, ``alpha`` and manifests are placed in the table."""
    from pipesim.study.envelope_sites import place_result, read_envelope

    try:
        env = read_envelope() if rows is None else rows
    except (OSError, KeyError, ValueError) as exc:
        return f"*The operating envelope's table could not be read ({exc}).*"
    out = ["| scenario | run | table, pipe | recorded [s] | peak rotor speed [rad/s] | alpha [rad] | "
           "whirl e-folds of the run | e-folds at which the envelope's holds left the wall | where | "
           "5 s hold at the peak | stator offset max [um] |", "|" + "---|" * 11]
    n = 0
    for scen, runs in study.results.items():
        for rid, res in runs.items():
            if not hasattr(res, "manifest") or not hasattr(res, "x"):
                continue
            plant = res.manifest.get("plant")
            if (plant.get("plant") if isinstance(plant, dict) else plant) != "mujoco":
                continue
            site = place_result(env, res)
            if site is None:
                continue
            n += 1
            w, a, on, tw = site["hold"]
            where = (f"inside, margin {site['margin']:.1f} e-folds" if site["inside"]
                     else f"outside, by {-site['margin']:.1f} e-folds")
            hold = f"{w:g} rad/s, {a:g}: " + ("on the wall" if on else f"left at {tw:.2f} s")
            budget = "none left it" if site["budget"] == float("inf") else f"{site['budget']:.1f}"
            off = site["stator_offset_max"]
            rec = f"{site['duration']:.3g}" + ("" if getattr(res, "ok", True) else
                                               f" (failed: {getattr(res, 'failure_cause', '') or 'failed'})")
            cells = (scen, rid, f"{site['params']}, {site['pipe']}", rec,
                     f"{site['speed_max']:.3g}", f"{site['alpha_min']:.2f} to {site['alpha_max']:.2f}",
                     f"{site['efolds']:.2f}", budget, where, hold, "n/a" if off != off else f"{off * 1e6:.3g}")
            out.append("| " + " | ".join(_md_escape(c) for c in cells) + " |")
    if not n:
        return "*No recorded MuJoCo run of a table the envelope holds.*"
    return "\n".join(out)


def _verdict_counts(rows: Sequence[ClaimRow]) -> str:
    from collections import Counter

    c = Counter(r.verdict for r in rows)
    return ", ".join(f"{v}: {n}" for v, n in sorted(c.items()))


def own_claims(scenarios) -> list:
    """The claims judged on runs of the named ``scenarios`` only (a study without the paper's
    scenarios reports these, e.g. ``obstacle_bypass``'s row)."""
    return [c for c in CLAIMS if c.judged and all(rid.split("/")[0] in scenarios for group in c.judged for rid in group)]


def _image(out_dir: Path, embed: bool):
    def img(png: Path, alt: str) -> str:
        if embed:
            return f"![{alt}](data:image/png;base64,{base64.b64encode(Path(png).read_bytes()).decode('ascii')})"
        return f"![{alt}]({Path(png).relative_to(out_dir).as_posix()})"

    return img


def _build_md(study: Study, figures: Mapping[str, Mapping[str, Path | None]], records: Sequence[RunRecord],
              out_dir: Path, *, wall_time: float, embed: bool,
              robustness: Mapping[str, Path] | None = None) -> tuple[str, list[ClaimRow]]:
    paper = any(name in PAPER_SCENARIOS for name in study.scenarios)
    own = own_claims(study.scenarios)
    rows = evaluate_claims(study) if paper else evaluate_claims(study, own) if own else []
    failed = [r for r in records if r.status != "ok"]
    titles = [getattr(sc, "title", "") or name for name, sc in study.scenarios.items()]
    parts = [
        "# pipesim: reproduction of Tourajzadeh et al. (2020)" if paper else f"# pipesim: {'; '.join(titles)}",
        "",
        f"Generated {_dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')} by `pipesim reproduce`"
        f"{' --quick (short horizons: the numbers are a smoke test, not the study)' if study.quick else ''}; "
        f"wall time {wall_time:.1f} s. Every value below comes from the runs listed at the end"
        + ("; the paper's values are quoted from its text, and where the text gives none the row says so."
           if paper else "."),
        "",
    ]
    if paper:
        parts += ["Columns: *paper model* = analytic plant on Eqs. 14-16 as printed, controllers on the same equations; "
                  "*corrected model* = analytic plant and controllers on the corrected equations (docs/errata.md); "
                  "*MuJoCo plant* = MuJoCo with controllers on the corrected model (paper-model controllers where "
                  "stated).", ""]
    stopped = [r for r in failed if r.status.startswith("failed: wall-time limit")]
    failed = [r for r in failed if r not in stopped]
    if failed:
        parts += [f"**{len(failed)} run(s) did not finish** (they keep what they computed; see *Runs*): "
                  + ", ".join(f"{r.scenario}/{r.run_id} ({r.status})" for r in failed), ""]
    if stopped:
        parts += [f"{len(stopped)} run(s) were stopped by the wall-time safety net (`--wall-limit`), which depends "
                  "on the machine: no claim is judged on them: " + ", ".join(f"{r.scenario}/{r.run_id}" for r in stopped),
                  ""]
    claims_head = (["## Claims (smoke check)", "", "This is `--quick`: short horizons check that every run, claim "
                    "and figure works; the verdicts below are not the study's (run without `--quick` for them).", ""]
                   if study.quick else ["## Claims", ""])
    if paper:
        parts += [*claims_head, f"Verdicts: {_verdict_counts(rows)}.", "", claims_markdown(rows, smoke=study.quick),
                  "", "## The open question: FL's error on the ADAMS plant, drag or model?", "",
                  "FL on MuJoCo (Table 3, Eq. 61) with and without the Eq. 60 drag, for each internal model. The share "
                  "of the drag is (RMS with drag - RMS without) / RMS with drag; the rest is what the internal model "
                  "gets wrong about the plant (with the corrected model: the MuJoCo plant's contact compliance and the "
                  "terms the 4-state model omits; with the paper model: its errata).", "", _open_question_md(study), ""]
    elif rows:
        parts += [*claims_head, "This study runs none of the paper's scenarios; the rows below are the claims its "
                  "own runs judge.", "", f"Verdicts: {_verdict_counts(rows)}.", "",
                  claims_markdown(rows, smoke=study.quick), ""]
    else:
        parts += ["This study runs none of the paper's scenarios, so the paper's claims table does not apply; its "
                  "runs are summarised under *Runs* and drawn under *Figures*.", ""]
    parts += ["## Operating envelope", "",
              "Where each MuJoCo run sits in the plant's operating envelope (docs/envelope.md: 5 s holds of rotor "
              "speed and alpha, gravity on; the table ships as pipesim/data/envelope.csv and is read here, nothing "
              "is simulated). The whirl of steady screw motion grows at s(phi_dot, alpha) (docs/stability.md); a run "
              "collects int s dt e-folds of it along its recorded path, against the fewest e-folds after which the "
              "envelope's holds of the same table and pipe, over the run's alpha range, left the wall (from the same "
              "start on the axis). Inside: fewer; the margin is the difference.", "", envelope_markdown(study), ""]
    if paper and robustness:
        from pipesim.study.robustness_report import robustness_markdown

        parts += [robustness_markdown(robustness, _image(out_dir, embed)), ""]
    parts += ["## Figures", ""]
    for scen, figs in figures.items():
        sc = study.scenarios.get(scen)
        parts += [f"### {sc.title if sc else scen}", ""]
        if sc is not None and sc.description:
            parts += [" ".join(sc.description.split()), ""]
        for kind, png in figs.items():
            if png is None:
                parts += [f"*{kind}: nothing to draw (runs missing).*", ""]
                continue
            parts += [_figure_caption(kind, sc), ""]
            if embed:
                data = base64.b64encode(Path(png).read_bytes()).decode("ascii")
                parts += [f"![{scen} {kind}](data:image/png;base64,{data})", ""]
            else:
                parts += [f"![{scen} {kind}]({Path(png).relative_to(out_dir).as_posix()})", ""]
    parts += ["## Runs", "", _runs_md(records), ""]
    return "\n".join(parts), rows


def _figure_caption(kind: str, scenario) -> str:
    """``*kind*: description (paper Fig. N)`` from the figure registry."""
    fk = FIGURES.get(kind)
    if fk is None:
        return f"*{kind}*"
    ref = paper_reference(kind, getattr(scenario, "paper_figures", ()))
    return f"*{kind}*: {fk.description}" + (f" ({ref})." if ref else ".")


def _md_to_html(md: str) -> str:
    """A small markdown-to-HTML converter for this report's constructs (headings, tables, images, paragraphs)."""
    import re

    title = next((ln.lstrip("#").strip() for ln in md.split("\n") if ln.startswith("# ")), "pipesim report")
    out = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title><style>",
           "body{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em;font-size:14px}",
           "table{border-collapse:collapse;font-size:12px;width:100%;table-layout:auto}"
           "td,th{border:1px solid #bbb;padding:3px 5px;vertical-align:top;overflow-wrap:anywhere}"
           "th{background:#eee;position:sticky;top:0}img{max-width:100%}",
           "td.v-reproduced{background:#d8f0d8}td.v-not-reproduced{background:#f6d2d2}"
           "td.v-not-checkable{background:#eee;color:#555}td.v-smoke{font-style:italic}",
           "nav{border:1px solid #ccc;padding:.3em 1em;margin:1em 0;background:#fafafa}nav li{margin:.1em 0}",
           "</style></head><body>"]
    heads = [(len(ln) - len(ln.lstrip("#")), ln.lstrip("#").strip()) for ln in md.split("\n")
             if ln.startswith("## ") or ln.startswith("### ")]
    anchors: dict[str, str] = {}
    toc = ["<nav><b>Contents</b><ul>"]
    for level, text in heads:
        anchor = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
        anchors.setdefault(text, anchor)
        toc.append(f"<li style='margin-left:{(level - 2) * 1.5}em'><a href='#{anchor}'>{html.escape(text)}</a></li>")
    toc.append("</ul></nav>")
    toc_done = False

    def inline(t: str) -> str:
        t = html.escape(t, quote=False)
        t = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", t)
        t = re.sub(r"`(.+?)`", r"<code>\1</code>", t)
        t = re.sub(r"(?<![\w*])\*(?!\s)(.+?)(?<!\s)\*(?![\w*])", r"<i>\1</i>", t)
        return t

    lines = md.split("\n")
    i = 0
    while i < len(lines):
        ln = lines[i]
        if ln.startswith("#"):
            level = len(ln) - len(ln.lstrip("#"))
            text = ln[level:].strip()
            if level >= 2 and not toc_done:
                out.extend(toc)               # the contents, before the first section
                toc_done = True
            ident = f" id='{anchors[text]}'" if text in anchors else ""
            out.append(f"<h{level}{ident}>{inline(text)}</h{level}>")
        elif ln.startswith("!["):
            m = re.match(r"!\[(.*?)\]\((.*)\)", ln)
            if m:
                out.append(f"<p><img alt='{html.escape(m.group(1))}' src='{m.group(2)}'></p>")
        elif ln.startswith("|"):
            rows = []
            while i < len(lines) and lines[i].startswith("|"):
                rows.append(lines[i])
                i += 1
            cells = [re.split(r"(?<!\\)\|", r.strip()[1:-1]) for r in rows if not re.match(r"^\|(-+\|)+$", r)]
            out.append("<table>")
            head = [c.strip() for c in cells[0]] if cells else []
            vcol = next((j for j, h in enumerate(head) if h.endswith("verdict")), None)
            for k, row in enumerate(cells):
                tag = "th" if k == 0 else "td"
                tds = []
                for j, c in enumerate(row):
                    c = c.strip().replace(chr(92) + '|', '|')
                    cls = ""
                    if tag == "td" and j == vcol:
                        v = re.sub(r"[*()]|, smoke check", "", c).strip()
                        cls = f" class='v-{v.replace(' ', '-')}{' v-smoke' if 'smoke check' in c else ''}'"
                    tds.append(f"<{tag}{cls}>{inline(c)}</{tag}>")
                out.append("<tr>" + "".join(tds) + "</tr>")
            out.append("</table>")
            continue
        elif ln.strip():
            out.append(f"<p>{inline(ln)}</p>")
        i += 1
    out.append("</body></html>")
    return "\n".join(out)


def write_report(out_dir: str | Path, study: Study, figures: Mapping[str, Mapping[str, Path | None]],
                 records: Sequence[RunRecord], *, wall_time: float = 0.0) -> tuple[Path, Path, list[ClaimRow]]:
    """Write ``report.md`` (figures linked) and ``report.html`` (figures embedded); returns both paths and the rows.

    A study of the paper's scenarios also gets the *Robustness* and *Sensitivity* sections when the
    package holds committed results (:mod:`pipesim.study.robustness_report`; figures in
    ``out_dir/robustness/``, drawn from the committed tables, no simulation); a ``--quick`` study
    (a smoke test of its own runs) leaves them out."""
    out = Path(out_dir)
    robust = None
    if any(name in PAPER_SCENARIOS for name in study.scenarios) and not study.quick:
        from pipesim.study.robustness_report import robustness_figures

        robust = robustness_figures(out / "robustness")
    md, rows = _build_md(study, figures, records, out, wall_time=wall_time, embed=False, robustness=robust)
    (out / "report.md").write_text(md, encoding="utf-8")
    md_embedded, _ = _build_md(study, figures, records, out, wall_time=wall_time, embed=True, robustness=robust)
    (out / "report.html").write_text(_md_to_html(md_embedded), encoding="utf-8")
    return out / "report.md", out / "report.html", rows
