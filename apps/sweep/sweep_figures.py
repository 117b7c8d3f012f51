#!/usr/bin/python3
"""Figures of a `proprio sweep` study (docs/sweep.md, "Figures").

    sweep_figures.py --study DIR

Reads DIR/study.json (parameters, metrics, pareto pair) and DIR/summary.csv (median, min, max per
dataset group x estimator x configuration) and writes, each atomically, into DIR/figures/:

  <metric>_vs_<parameter>.png   the median of the metric over the logs of each group against the
                                first numeric parameter, one line per estimator and group (and
                                value of the other parameters), min..max as a band
  pareto_<a>_<b>.png            every configuration's medians |a| against |b| (both minimised),
                                the Pareto front of each estimator and group drawn through the
                                configurations no other one beats in both, points labelled with
                                the parameter values
"""

import argparse
import csv
import json
import math
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def num(s):
    try:
        v = float(s)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def save_atomic(fig, path):
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp_" + os.path.basename(path), suffix=".png")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    plt.close(fig)


def safe(name):
    """A file-name form of a key: "*.contact.epsilon_fraction" -> "all_contact_epsilon_fraction"."""
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name.replace("*", "all"))


def pareto_front(points):
    """Indices of the points no other point beats in both coordinates (minimising both)."""
    front = []
    for i, (a, b) in enumerate(points):
        if not any((a2 <= a and b2 <= b) and (a2 < a or b2 < b) for j, (a2, b2) in enumerate(points) if j != i):
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", required=True)
    args = ap.parse_args()
    with open(os.path.join(args.study, "study.json")) as f:
        meta = json.load(f)
    with open(os.path.join(args.study, "summary.csv")) as f:
        rows = list(csv.DictReader(f))
    params = meta["parameters"]
    metrics = [m["name"] for m in meta["metrics"]]
    out = os.path.join(args.study, "figures")
    os.makedirs(out, exist_ok=True)
    written = []

    # The x parameter: the first one with numeric values.
    xparam = next((p for p in params if any(num(r[p]) is not None for r in rows)), None)
    if xparam is not None:
        others = [p for p in params if p != xparam]
        for m in metrics:
            fig, ax = plt.subplots(figsize=(7, 4.5))
            series = {}
            for r in rows:
                x = num(r[xparam])
                y = num(r[m + "_median"])
                if x is None or y is None:
                    continue
                label = r["estimator"] + " / " + r["group"] + "".join(f", {p}={r[p]}" for p in others if r[p])
                series.setdefault(label, []).append((x, y, num(r[m + "_min"]), num(r[m + "_max"])))
            for label, pts in sorted(series.items()):
                pts.sort()
                xs = [p[0] for p in pts]
                line, = ax.plot(xs, [p[1] for p in pts], "o-", label=label)
                if len(pts) > 1 and all(p[2] is not None for p in pts):
                    ax.fill_between(xs, [p[2] for p in pts], [p[3] for p in pts], color=line.get_color(), alpha=0.15)
            if not series:
                plt.close(fig)
                continue
            ax.set_xlabel(xparam)
            ax.set_ylabel(m + " (median over logs; band: min..max)")
            ax.set_title(f"{meta['name']}: {m} vs {xparam}")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
            fig.tight_layout()
            path = os.path.join(out, f"{safe(m)}_vs_{safe(xparam)}.png")
            save_atomic(fig, path)
            written.append(path)

    if meta.get("pareto"):
        a, b = meta["pareto"]
        fig, ax = plt.subplots(figsize=(7, 5))
        groups = {}
        for r in rows:
            va, vb = num(r[a + "_median"]), num(r[b + "_median"])
            if va is None or vb is None:
                continue
            groups.setdefault(r["estimator"] + " / " + r["group"], []).append(
                (abs(va), abs(vb), ", ".join(r[p] for p in params if r[p])))
        for label, pts in sorted(groups.items()):
            sc = ax.scatter([p[0] for p in pts], [p[1] for p in pts], label=label, s=25)
            front = pareto_front([(p[0], p[1]) for p in pts])
            ax.plot([pts[i][0] for i in front], [pts[i][1] for i in front], "-", color=sc.get_facecolor()[0], alpha=0.7)
            for p in pts:
                if p[2]:
                    ax.annotate(p[2], (p[0], p[1]), fontsize=6, xytext=(3, 3), textcoords="offset points")
        if groups:
            ax.set_xlabel(f"|{a}| (median over logs)")
            ax.set_ylabel(f"|{b}| (median over logs)")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title(f"{meta['name']}: Pareto front of |{a}| and |{b}| (lines: non-dominated)")
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7)
            fig.tight_layout()
            path = os.path.join(out, f"pareto_{safe(a)}_{safe(b)}.png")
            save_atomic(fig, path)
            written.append(path)
        else:
            plt.close(fig)
    for p in written:
        print("wrote", p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
