"""The report's *Robustness* and *Sensitivity* sections, from the committed sweep results only.

:func:`robustness_figures` draws the figures of the committed Monte Carlo summary
(``data/robustness/montecarlo_adams.csv``) and of the committed one-at-a-time sweeps
(``data/sensitivity/``) into a folder; :func:`robustness_markdown` writes the two sections around
them. Nothing here runs a simulation; without committed results both return nothing and the
report has no such section.
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Callable, Mapping

from pipesim.study.sensitivity import (PARAMETER_LABELS, dependence, dependence_text, draw_claim_sensitivity,
                                       draw_lqr_vs_smc, lqr_vs_smc, montecarlo_table, sensitivity_tables)
from pipesim.sweeps.robustness import OUTPUTS, draw_montecarlo, rank_sensitivity, success_stats

__all__ = ["robustness_figures", "robustness_markdown", "distribution_rows"]

_MC_SPEC = "montecarlo_adams"


def distribution_rows(spec_name: str = _MC_SPEC) -> list[tuple[str, str]]:
    """``(input, distribution)`` of each random axis of a shipped sweep spec."""
    text = (resources.files("pipesim") / "data" / "sweeps" / f"{spec_name}.toml").read_text(encoding="utf-8")
    out = []
    for a in tomllib.loads(text).get("axes", []):
        d = a.get("dist")
        if d == "uniform":
            out.append((a["key"], f"uniform {a['low']:g} to {a['high']:g}"))
        elif d == "normal":
            out.append((a["key"], f"normal, mean {a['mean']:g}, std {a['std']:g}"))
        elif d == "lognormal":
            m, s = math.exp(a["mean"]), a["sigma"]
            out.append((a["key"], f"log-normal, median {m:.3g}, sigma of the log {s:g} "
                                  f"(95 %: {m * math.exp(-1.96 * s):.3g} to {m * math.exp(1.96 * s):.3g})"))
        elif d == "choice":
            out.append((a["key"], f"one of {a['values']}"))
    return out


def robustness_figures(out_dir: str | Path) -> dict[str, Path] | None:
    """Draw the figures of the committed results into ``out_dir``; None if nothing is committed."""
    from pipesim.study.claims import CLAIMS

    out = Path(out_dir)
    figs: dict[str, Path] = {}
    mc = montecarlo_table()
    if mc is not None:
        p = draw_montecarlo(mc, out, title=_MC_SPEC)
        figs.update({k: v for k, v in p.items() if v.suffix == ".png"})
        g = draw_groups(mc, out)
        if g is not None:
            figs["groups"] = g
    tables = sensitivity_tables()
    if tables:
        for c in CLAIMS:
            if c.sensitivity is not None:
                figs[f"claim:{c.key}"] = draw_claim_sensitivity(c.key, c.claim, c.sensitivity, out, tables)
        figs["controllers"] = draw_lqr_vs_smc(out, tables)
    return figs or None


def _md(text: str) -> str:
    """A table cell: '|' escaped."""
    return str(text).replace("|", "\\|")


def _g(v: float) -> str:
    return "n/a" if not math.isfinite(v) else f"{v:.3g}"


def _groups_markdown(t) -> list[str]:
    """Two physical groupings of the inputs: the axle friction torque Gamma b mu F_N (Eq. 13) and the
    traction mu_wall F_N, against the phi error, the failures and SMC against computed LQR."""
    import numpy as np
    from scipy.stats import spearmanr

    from pipesim.params import load_params

    need = ("set.axle_friction", "set.normal_force", "set.wall_friction")
    if not all(c in t.inputs for c in need) or not {"smc", "lqr_computed"} <= set(t.variants):
        return []
    p = load_params("table3")
    out = []
    rows = t.of("smc")
    torque = np.array([p.n_wheels * p.leg_length * float(r["set.axle_friction"]) * float(r["set.normal_force"])
                       for r in rows])
    traction = np.array([float(r["set.wall_friction"]) * float(r["set.normal_force"]) for r in rows])
    e_s, e_l = t.column("phi_err_rms", "smc"), t.column("phi_err_rms", "lqr_computed")
    ok = np.isfinite(e_s) & np.isfinite(e_l) & np.array([r["status"] == "ok" for r in rows])
    rho = float(spearmanr(torque[ok], e_s[ok]).statistic)
    lqr_wins = ok & (e_l < e_s)
    out.append(f"**Physical groupings.** SMC's RMS phi error is a function of the axle friction torque "
               f"Gamma b mu F_N (Eq. 13; Spearman {rho:.3f} over the {int(ok.sum())} finished draws, against "
               f"{_spearman(t, 'set.axle_friction', 'smc'):.2f} for mu alone). The computed LQR has the smaller RMS "
               f"phi error at {int(lqr_wins.sum())} of {int(ok.sum())} draws: every draw with Gamma b mu F_N above "
               f"{torque[ok & ~lqr_wins].max():.3g} N m, none below {torque[lqr_wins].min():.3g} N m (at the chosen "
               f"values it is {p.n_wheels * p.leg_length * p.axle_friction * p.normal_force:.3g} N m).")
    fail = np.array([r["outcome"] != "attracted" for r in rows])
    draws = {v: {j for j, r in enumerate(t.of(v)) if r["outcome"] != "attracted"} for v in t.variants}
    same = len({frozenset(d) for d in draws.values()}) == 1
    if fail.any() and (~fail).any():
        out.append(("The failures are the same draws for every controller" if same else "SMC's failures")
                   + ": each draw with a traction mu_wall F_N "
                   f"up to {traction[fail].max():.3g} N slips ({int(fail.sum())} draws), each from "
                   f"{traction[~fail].min():.3g} N up succeeds.")
    return [" ".join(out)]


def _grouped(t):
    """``(axle friction torque [N m], traction [N])`` per draw (member order of one variant), or None."""
    import numpy as np

    from pipesim.params import load_params

    need = ("set.axle_friction", "set.normal_force", "set.wall_friction")
    if not all(c in t.inputs for c in need):
        return None
    p = load_params("table3")
    rows = t.of(t.variants[0])
    mu, fn, mw = (np.array([float(r[c]) for r in rows]) for c in need)
    return p.n_wheels * p.leg_length * mu * fn, mw * fn


def draw_groups(t, out_dir: str | Path) -> Path | None:
    """``robustness_groups.png``: each controller's RMS phi error against the axle friction torque
    Gamma b mu F_N, and the outcome against the traction mu_wall F_N (None without those inputs)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    g = _grouped(t)
    if g is None:
        return None
    torque, traction = g
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.2), gridspec_kw={"width_ratios": [1.6, 1]})
    for v, c in zip(t.variants, ("C0", "C1", "C2", "C3")):
        ok = np.array([r["status"] == "ok" for r in t.of(v)])
        a1.scatter(torque[ok], t.column("phi_err_rms", v)[ok], s=6, color=c, label=v)
    a1.set_yscale("log")
    a1.set_xlabel("axle friction torque Gamma b mu F_N [N m]")
    a1.set_ylabel("RMS phi error [rad]")
    a1.set_title("RMS phi error of the finished runs against the axle friction torque (Eq. 13)", fontsize=9)
    a1.grid(alpha=0.3, which="both")
    a1.legend(fontsize=8, markerscale=2)
    v0 = t.variants[0]
    fail = np.array([r["outcome"] != "attracted" for r in t.of(v0)])
    jitter = np.random.default_rng(0).uniform(-0.3, 0.3, len(fail))
    a2.scatter(traction[~fail], jitter[~fail], s=6, color="#2ca02c", label="succeeds (every controller)"
               if len({frozenset(j for j, r in enumerate(t.of(v)) if r["outcome"] != "attracted")
                       for v in t.variants}) == 1 else f"succeeds ({v0})")
    a2.scatter(traction[fail], 1 + jitter[fail], s=14, color="#ff7f0e", label="slips")
    a2.set_yticks([0, 1], ["succeeds", "fails"])
    a2.set_ylim(-0.6, 1.6)
    a2.set_xlabel("traction mu_wall F_N [N]")
    a2.set_title("outcome against the traction", fontsize=9)
    a2.grid(alpha=0.3, axis="x")
    a2.legend(fontsize=8, loc="center right")
    fig.suptitle(f"{_MC_SPEC}: the inputs grouped as the physics groups them", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    path = Path(out_dir) / "robustness_groups.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _spearman(t, col: str, variant: str) -> float:
    import numpy as np
    from scipy.stats import spearmanr

    x, y = t.column(col, variant), t.column("phi_err_rms", variant)
    ok = np.isfinite(x) & np.isfinite(y) & np.array([r["status"] == "ok" for r in t.of(variant)])
    return float(spearmanr(x[ok], y[ok]).statistic)


def _mc_markdown(figs: Mapping[str, Path], img: Callable[[Path, str], str]) -> list[str]:
    t = montecarlo_table()
    if t is None:
        return []
    stats = success_stats(t)
    sens = rank_sensitivity(t)
    n = stats[0]["n"] if stats else 0
    lines = ["## Robustness: Monte Carlo on the MuJoCo plant", "",
             f"The ADAMS study's run (Table 3, Eq. 61 over 4 s, Eq. 60 drag) with {n} draws of the uncertain values "
             "around the parameter file's (spec `montecarlo_adams`, committed summary "
             "`data/robustness/montecarlo_adams.csv`); the same draws for each controller (paired). Success: the run "
             "reaches 4 s without a failure and ends within 0.05 rad in phi and alpha.", "",
             "| input | distribution |", "|---|---|"]
    lines += [f"| {k} | {d} |" for k, d in distribution_rows()]
    lines += ["", "| controller | members | succeed | rate | 95 % Wilson | 95 % Clopper-Pearson | other outcomes | "
              "RMS phi error median / 95 % / max [rad] | RMS alpha error median / 95 % [rad] | peak abs T_m median / "
              "95 % [N m] | peak abs T_s median / 95 % [N m] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in stats:
        other = ", ".join(f"{k} {v}" for k, v in s["outcomes"].items() if k != "attracted") or "none"
        lines.append(
            f"| {s['variant']} | {s['n']} | {s['successes']} | {100 * s['rate']:.1f} % | "
            f"{100 * s['wilson_lo']:.1f}-{100 * s['wilson_hi']:.1f} % | {100 * s['cp_lo']:.1f}-{100 * s['cp_hi']:.1f} % | "
            f"{other} | {_g(s['phi_err_rms_q50'])} / {_g(s['phi_err_rms_q95'])} / {_g(s['phi_err_rms_max'])} | "
            f"{_g(s['alpha_err_rms_q50'])} / {_g(s['alpha_err_rms_q95'])} | {_g(s['T_m_max_q50'])} / "
            f"{_g(s['T_m_max_q95'])} | {_g(s['T_s_max_q50'])} / {_g(s['T_s_max_q95'])} |")
    failed = [r for r in t.rows if r["outcome"] != "attracted"]
    if failed and len(failed) <= 20:
        params = list(t.parameters)
        lines += ["", "The members that did not succeed, with their draws:", "",
                  "| controller | member | outcome | at t [s] | cause | " + " | ".join(p.removeprefix("set.") for p in params)
                  + " |", "|---|---|---|---|---|" + "---|" * len(params)]
        for r in failed:
            lines.append(f"| {r['variant']} | {r['member']} | {r['outcome']} | {_g(float(r['failure_time']))} | "
                         f"{r['failure_cause'] or '-'} | " + " | ".join(_g(float(r[p])) for p in params) + " |")
    lines += ["", *_groups_markdown(t)]
    lines += ["", "What drives each output: the standardised rank regression coefficient (SRRC) of each input on a "
              "plain Monte Carlo sample of independent inputs (SRRC^2 is the input's share of the output's rank "
              "variance; the rank R^2 says how much of it a monotone additive model explains, the rest being "
              "interactions or non-monotone effects). Top three inputs by abs SRRC:", "",
              "| controller | output | rank R^2 | top inputs (SRRC; PRCC) |", "|---|---|---|---|"]
    for s in stats:
        for o in (*OUTPUTS, "failure"):
            rows = [r for r in sens if r["variant"] == s["variant"] and r["output"] == o and math.isfinite(r["srrc"])]
            if not rows:
                continue
            rows.sort(key=lambda r: -abs(r["srrc"]))
            lab = "failure" if o == "failure" else OUTPUTS[o][0]
            top = "; ".join(f"{r['parameter'].removeprefix('set.')} {r['srrc']:+.2f} ({r['prcc']:+.2f})" for r in rows[:3])
            lines.append(f"| {s['variant']} | {_md(lab)} | {rows[0]['rank_r2']:.2f} | {top} |")
    lines.append("")
    for k, alt in (("distributions", "success rates and distributions"), ("sensitivity_png", "rank sensitivity"),
                   ("scatter", "strongest driver of the phi error"), ("groups", "inputs grouped")):
        if k in figs:
            lines += [img(figs[k], alt), ""]
    return lines


def _sens_markdown(figs: Mapping[str, Path], img: Callable[[Path, str], str]) -> list[str]:
    from pipesim.study.claims import CLAIMS

    tables = sensitivity_tables()
    if not tables:
        return []
    lines = ["## Sensitivity: what the verdicts depend on", "",
             "Each value the paper does not give (chosen in `data/params/table3.toml`) swept alone over its plausible "
             f"range, the others as chosen: {', '.join(PARAMETER_LABELS[p] for p in tables if p in PARAMETER_LABELS)} "
             "(specs `sensitivity_NAME`, committed summaries `data/sensitivity/`). Each claim judged on one run per "
             "controller of the ADAMS study applies its own criterion at every swept value:", "",
             "| claim | measure | where the verdict flips |", "|---|---|---|"]
    for c in CLAIMS:
        if c.sensitivity is not None:
            lines.append(f"| {c.key}: {_md(c.claim)} | {_md(c.sensitivity.label)} | "
                         f"{_md(dependence_text(dependence(c.sensitivity, tables)))} |")
    lines.append("")
    rows = lqr_vs_smc(tables)
    both = [r for r in rows if math.isfinite(r[2]) and math.isfinite(r[3])]
    beats = [r for r in both if r[3] < r[2]]
    lines += [f"**Computed LQR against SMC on MuJoCo.** Over the {len(both)} swept values where both finish, the "
              f"computed LQR has the smaller RMS phi error at {len(beats)}."]
    mc = montecarlo_table()
    if mc is not None:
        import numpy as np

        s, q = mc.column("phi_err_rms", "smc"), mc.column("phi_err_rms", "lqr_computed")
        ok = np.isfinite(s) & np.isfinite(q)
        if ok.any():
            lines[-1] += (f" Over the Monte Carlo draws (paired) it is smaller at {int(np.sum(q[ok] < s[ok]))} of "
                          f"{int(ok.sum())} (median ratio LQR/SMC {np.median(q[ok] / s[ok]):.3g}).")
    lines.append("")
    for c in CLAIMS:
        if f"claim:{c.key}" in figs:
            lines += [img(figs[f"claim:{c.key}"], f"sensitivity of {c.key}"), ""]
    if "controllers" in figs:
        lines += [img(figs["controllers"], "controllers against each chosen value"), ""]
    return lines


def robustness_markdown(figs: Mapping[str, Path] | None, img: Callable[[Path, str], str]) -> str:
    """The two sections (markdown; '' without committed results); ``img(path, alt)`` writes a figure line."""
    if not figs:
        return ""
    return "\n".join(_mc_markdown(figs, img) + _sens_markdown(figs, img))
