"""Tables of the grasp-manifold sweep: steps.csv, the summary beside the paper's Table I, Markdown."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

#: Paper Table I: steps to convergence per c_τ (higher c_τ did not converge in 10 000 steps).
PAPER_TABLE_I = {0.0: 3712, 0.1: 4210, 0.2: 4792, 0.3: 5849, 0.4: 6788, 0.5: 8451}
#: The highest c_τ at which the paper's hand converged.
PAPER_HIGHEST_CONVERGED = 0.5


def paper_ratio(c_tau: float) -> float | None:
    """steps(c_τ)/steps(0) of the paper's Table I (None where it did not converge)."""
    s = PAPER_TABLE_I.get(round(c_tau, 6))
    return None if s is None else s / PAPER_TABLE_I[0.0]


def write_steps_csv(path: str | Path, rows: list[dict]) -> None:
    """One row per run: method, c_tau, seed, steps (empty when not converged), target (−1 if none)."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["method", "c_tau", "seed", "steps", "target"])
        for r in rows:
            w.writerow([r["method"], f"{r['c_tau']:.2f}", r["seed"], "" if r["steps"] is None else r["steps"],
                        r.get("target", -1)])


def read_steps_csv(path: str | Path) -> list[dict]:
    """Inverse of :func:`write_steps_csv`."""
    with open(path, newline="") as fh:
        return [dict(method=r["method"], c_tau=float(r["c_tau"]), seed=int(r["seed"]),
                     steps=int(r["steps"]) if r["steps"] else None, target=int(r.get("target") or -1))
                for r in csv.DictReader(fh)]


def summarize(rows: list[dict]) -> list[dict]:
    """Per (method, c_τ): runs, converged, not_converged, median / q25 / q75 (a run that did not
    converge counts as longer than any that did, so these are inf when it is that run's rank),
    min / max over converged runs, and ratio = median / median at c_τ = 0 of the same method."""
    out = []
    methods = list(dict.fromkeys(r["method"] for r in rows))
    for m in methods:
        cs = sorted({r["c_tau"] for r in rows if r["method"] == m})
        base = None
        for c in cs:
            s = np.array([np.inf if r["steps"] is None else r["steps"] for r in rows
                          if r["method"] == m and r["c_tau"] == c], float)
            conv = s[np.isfinite(s)]
            med, q25, q75 = (np.quantile(s, x, method="inverted_cdf") if len(s) else np.nan
                             for x in (0.5, 0.25, 0.75))
            if c == 0.0:
                base = med
            out.append(dict(method=m, c_tau=c, runs=len(s), converged=len(conv), not_converged=len(s) - len(conv),
                            median=float(med), q25=float(q25), q75=float(q75),
                            min=float(conv.min()) if len(conv) else np.inf,
                            max=float(conv.max()) if len(conv) else np.inf,
                            ratio=float(med / base) if base and np.isfinite(med) and np.isfinite(base) else np.inf))
    return out


def highest_converged(summary: list[dict], method: str, rule: str = "median") -> float | None:
    """Highest c_τ at which the median run (rule="median") or any run (rule="any") converged."""
    ok = [s["c_tau"] for s in summary if s["method"] == method
          and (np.isfinite(s["median"]) if rule == "median" else s["converged"] > 0)]
    return max(ok) if ok else None


def _fmt(x: float) -> str:
    return "n/c" if not np.isfinite(x) else f"{x:.0f}"


def markdown_table(summary: list[dict], max_steps: int = 10000) -> str:
    """The sweep beside the paper's Table I (medians; n/c = not converged in ``max_steps``)."""
    methods = list(dict.fromkeys(s["method"] for s in summary))
    cs = sorted({s["c_tau"] for s in summary})
    by = {(s["method"], s["c_tau"]): s for s in summary}
    head = ["c_τ", "paper steps", "paper ratio"]
    for m in methods:
        head += [f"{m} median", f"{m} IQR", f"{m} ratio", f"{m} n/c"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in cs:
        ps = PAPER_TABLE_I.get(round(c, 6))
        pr = paper_ratio(c)
        cells = [f"{c:.1f}", str(ps) if ps else "n/c", f"{pr:.2f}" if pr else "—"]
        for m in methods:
            s = by.get((m, c))
            if s is None:
                cells += ["", "", "", ""]
                continue
            ratio = f"{s['ratio']:.2f}" if np.isfinite(s["ratio"]) else "—"
            cells += [_fmt(s["median"]), f"{_fmt(s['q25'])}–{_fmt(s['q75'])}", ratio,
                      f"{s['not_converged']}/{s['runs']}"]
        lines.append("| " + " | ".join(cells) + " |")
    notes = [f"Medians over seeds; IQR = 25th–75th percentile; n/c = not converged within {max_steps} steps "
             f"(a run that did not converge ranks above every run that did); ratio = median / median at c_τ = 0."]
    for m in methods:
        notes.append(f"{m}: highest c_τ with a converged median {highest_converged(summary, m)}, "
                     f"with any converged run {highest_converged(summary, m, 'any')} "
                     f"(paper: {PAPER_HIGHEST_CONVERGED}).")
    return "\n".join(lines) + "\n\n" + "\n".join(notes) + "\n"
