#!/usr/bin/python3
"""One table estimator x scenario x engine from the runs of apps/scenario_sweep.sh.

    sweep_table.py --out SWEEP CASE [CASE ...]

CASE is <engine>_<scenario>; SWEEP/runs/CASE/<estimator>/metrics.json holds the metrics of every
estimator (docs/evaluation.md). Writes SWEEP/table.md, SWEEP/table.csv and SWEEP/table.png
(|z drift| and ATE per scenario, one bar per estimator and engine), each atomically. The metrics
are the "overall" set of metrics.json (the whole common span):

  z drift [m]        final_drift_m[2]
  xy drift [m]       xy_drift_m
  drift % dist       drift_pct_distance (null under 1 m travelled: trotting in place)
  ATE [m]            ate_m (yaw + translation alignment)
  roll, pitch RMSE   roll_pitch_rmse_deg [deg]
  NEES p, NEES v     nees_p_mean, nees_v_mean (3 for a consistent estimator; null without a covariance)
  NEES p > 95 %      nees_p_above_chi2_95 (fraction of samples above the chi-square(3) 95 % bound)

A metric that does not apply is empty in the CSV and "-" in the Markdown.
"""

import argparse
import json
import math
import os
import sys
import tempfile

COLUMNS = [
    # (csv name, markdown header, path in "overall", format)
    ("z_drift_m", "z drift [m]", ("final_drift_m", 2), "{:+.3f}"),
    ("xy_drift_m", "xy drift [m]", ("xy_drift_m", None), "{:.3f}"),
    ("drift_pct_distance", "drift % dist", ("drift_pct_distance", None), "{:.2f}"),
    ("distance_m", "distance [m]", ("distance_m", None), "{:.1f}"),
    ("ate_m", "ATE [m]", ("ate_m", None), "{:.3f}"),
    ("roll_rmse_deg", "roll RMSE [deg]", ("roll_pitch_rmse_deg", 0), "{:.2f}"),
    ("pitch_rmse_deg", "pitch RMSE [deg]", ("roll_pitch_rmse_deg", 1), "{:.2f}"),
    ("nees_p_mean", "NEES p", ("nees_p_mean", None), "{:.3g}"),
    ("nees_v_mean", "NEES v", ("nees_v_mean", None), "{:.3g}"),
    ("nees_p_above_chi2_95", "NEES p > 95 %", ("nees_p_above_chi2_95", None), "{:.2f}"),
]


def value(overall, path):
    key, index = path
    v = overall.get(key)
    if v is None:
        return None
    if index is not None:
        v = v[index] if isinstance(v, list) and len(v) > index else None
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return None
    return float(v)


def write_atomic(path, data, binary=False):
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp_" + os.path.basename(path))
    with os.fdopen(fd, "wb" if binary else "w") as f:
        f.write(data)
    os.replace(tmp, path)


def load(out, cases):
    rows = []
    for case in cases:
        engine, _, scenario = case.partition("_")
        run = os.path.join(out, "runs", case)
        if not os.path.isdir(run):
            raise SystemExit(f"sweep_table: {run}: no run folder")
        estimators = sorted(e for e in os.listdir(run) if os.path.isfile(os.path.join(run, e, "metrics.json")))
        if not estimators:
            raise SystemExit(f"sweep_table: {run}: no estimator with metrics.json")
        for est in estimators:
            with open(os.path.join(run, est, "metrics.json"), encoding="utf-8") as f:
                overall = json.load(f)["overall"]
            rows.append({"estimator": est, "scenario": scenario, "engine": engine,
                         **{c[0]: value(overall, c[2]) for c in COLUMNS}})
    return rows


def csv_text(rows):
    head = ["estimator", "scenario", "engine"] + [c[0] for c in COLUMNS]
    lines = [",".join(head)]
    for r in rows:
        cells = [r["estimator"], r["scenario"], r["engine"]]
        cells += ["" if r[c[0]] is None else repr(r[c[0]]) for c in COLUMNS]
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def md_text(rows):
    head = ["estimator", "scenario", "engine"] + [c[1] for c in COLUMNS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["estimator"], r["scenario"], r["engine"]]
        cells += ["-" if r[c[0]] is None else c[3].format(r[c[0]]) for c in COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def figure(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    series = list(dict.fromkeys((r["estimator"], r["engine"]) for r in rows))
    fig, axes = plt.subplots(2, 1, figsize=(max(8, 1.2 * len(scenarios)), 7), sharex=True)
    width = 0.8 / max(1, len(series))
    x = np.arange(len(scenarios))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (est, eng) in enumerate(series):
        for ax, key in zip(axes, ("z_drift_m", "ate_m")):
            vals = []
            for s in scenarios:
                v = next((r[key] for r in rows if r["scenario"] == s and r["estimator"] == est and r["engine"] == eng), None)
                vals.append(abs(v) if v is not None else np.nan)
            ax.bar(x + (i - (len(series) - 1) / 2) * width, vals, width, label=f"{est} ({eng})",
                   color=colors[i % len(colors)], hatch="//" if eng == "mujoco" else None)
    axes[0].set_ylabel("|z drift| [m]")
    axes[1].set_ylabel("ATE [m]")
    for ax in axes:
        ax.set_yscale("log")
        ax.grid(True, axis="y", alpha=0.3)
    axes[1].set_xticks(x)
    axes[1].set_xticklabels(scenarios, rotation=30, ha="right")
    axes[0].legend(fontsize=7, ncol=3)
    axes[0].set_title("every estimator x scenario x engine (default options)")
    fig.tight_layout()
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp_table", suffix=".png")
    os.close(fd)
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="the sweep folder (with runs/)")
    ap.add_argument("cases", nargs="+", help="<engine>_<scenario> run folders under OUT/runs")
    a = ap.parse_args(argv)
    rows = load(a.out, a.cases)
    write_atomic(os.path.join(a.out, "table.csv"), csv_text(rows))
    md = md_text(rows)
    write_atomic(os.path.join(a.out, "table.md"), md)
    figure(rows, os.path.join(a.out, "table.png"))
    sys.stdout.write(md)
    print(f"\nwrote {os.path.join(a.out, 'table.md')}, table.csv and table.png ({len(rows)} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
