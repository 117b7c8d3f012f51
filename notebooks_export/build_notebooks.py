#!/usr/bin/python3
"""Builds the notebooks of notebooks_export/ with nbformat (the .ipynb files are generated: edit
this script, then run it).

    build_notebooks.py           write figures.ipynb and metrics.ipynb next to this script
    build_notebooks.py --check   exit 1 when a committed notebook differs from what it would write

The notebooks import render.py from their own folder, so what they draw is exactly what
`proprio plot` writes. They read the run folders named in the environment variable PROPRIO_RUNS
(os.pathsep separated), by default ../out/demo (what `./proprio.sh demo` writes).
"""

import os
import sys

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = os.path.dirname(os.path.abspath(__file__))

SETUP = '''import os
import sys

import matplotlib.pyplot as plt

sys.path.insert(0, os.path.abspath(""))  # this folder, notebooks_export/
import render

# Run folders written by `proprio run` (PROPRIO_RUNS, separated by os.pathsep).
RUNS = os.environ.get("PROPRIO_RUNS", os.path.join("..", "out", "demo")).split(os.pathsep)
runs = [render.Run(r) for r in RUNS]
for r in runs:
    print(r.name, "->", r.dataset_dir, "| terrain", r.meta["terrain"], "| estimators",
          [e.name for e in r.estimators])'''


def figures_notebook():
    cells = [
        new_markdown_cell(
            "# proprio figures\n\n"
            "Redraws every figure of `proprio plot` from the exported files of one or more run folders "
            "(`OUT/run.json`, `OUT/<estimator>/trajectory.csv`, `legodom.csv`, `contacts.csv`, "
            "`metrics.json`) and the dataset they name (`imu.csv`, `groundtruth.csv`, `contacts.csv`, "
            "`meta.yaml`). Set `PROPRIO_RUNS` before starting Jupyter to choose the runs; the default is "
            "`../out/demo`. Definitions of every metric and alignment: `docs/evaluation.md`."),
        new_code_cell(SETUP),
        new_markdown_cell(
            "## The exported files\n\n"
            "Every CSV loads as a dict of numpy columns (`render.read_csv`). `trajectory.csv` has "
            "`t, px, py, pz, qw, qx, qy, qz, vx, vy, vz` and, when the estimator provides them, the bias "
            "and `var_*` covariance-diagonal columns (`datasets/FORMAT.md`, \"Outputs\")."),
        new_code_cell(
            "est = runs[0].estimators[0]\n"
            "print(est.name, 'trajectory.csv columns:', list(est.traj))\n"
            "print(len(est.traj['t']), 'samples from', est.traj['t'][0], 'to', est.traj['t'][-1], 's')\n"
            "if est.legodom is not None:\n"
            "    print('legodom.csv columns:', list(est.legodom))\n"
            "if est.contacts is not None:\n"
            "    print('contacts.csv columns:', list(est.contacts))\n"
            "yaw, t = est.start_alignment()\n"
            "print('start alignment: yaw %.4f deg, t = %s m' % (yaw * 57.29577951308232, t))"),
        new_markdown_cell(
            "## Fig. 2: specific force and vertical GRF, rigid vs soft\n\n"
            "z specific force of the IMU in the base frame and, per foot, the true vertical force and "
            "the estimator's |F|, over 2 s, stance phases (true contact) shaded. The rigid and soft "
            "windows come from the runs given (or one mixed run's segments, or sibling run folders)."),
        new_code_cell(
            "fig, notes = render.fig_accz_grf(runs)\n"
            "for n in notes:\n"
            "    print('note:', n)\n"
            "plt.show()"),
        new_markdown_cell(
            "## Fig. 3: position and velocity, fused vs leg odometry vs ground truth\n\n"
            "Whole run (top two rows) and a 2 s zoom of the velocity (bottom row; 30-32 s as in the "
            "paper when the run is long enough). Estimates are drawn after the start alignment "
            "(yaw + translation over the first second), so the gap to the truth is the drift."),
        new_code_cell(
            "for r in runs:\n"
            "    render.fig_posvel(r)\n"
            "plt.show()"),
        new_markdown_cell(
            "## Error against time with 3-sigma bands\n\n"
            "Estimate minus truth in the estimator's own world axes, with +-3 sigma from the covariance "
            "diagonal (`var_p`, `var_v`) where the estimator exports it."),
        new_code_cell(
            "for r in runs:\n"
            "    if r.gt is not None:\n"
            "        render.fig_error(r)\n"
            "plt.show()"),
        new_markdown_cell("## Drift per estimator and terrain\n\nFrom each estimator's `metrics.json` "
                          "(`proprio evaluate`)."),
        new_code_cell(
            "fig = render.fig_drift_bars(runs)\n"
            "if fig is None:\n"
            "    print('no metrics.json: run `proprio evaluate --run OUT` first')\n"
            "plt.show()"),
    ]
    return new_notebook(cells=cells, metadata={
        "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
        "language_info": {"name": "python"}})


def metrics_notebook():
    cells = [
        new_markdown_cell(
            "# proprio metrics\n\n"
            "Loads `metrics.json` of every estimator of the runs in `PROPRIO_RUNS` (default "
            "`../out/demo`) and tabulates the main metrics per terrain, as `proprio compare` does. "
            "Definitions: `docs/evaluation.md`."),
        new_code_cell(SETUP),
        new_code_cell(
            "KEYS = ['ate_m', 'ate_se3_m', 'z_drift_rate_m_per_min', 'xy_drift_m', 'drift_pct_distance',\n"
            "        'vel_rmse_mps', 'roll_pitch_rmse_deg', 'yaw_drift_deg_per_min', 'rpe_1s_m', 'rpe_10s_m',\n"
            "        'nees_p_mean', 'nees_v_mean', 'contact_precision', 'contact_recall',\n"
            "        'touchdown_latency_ms', 'liftoff_latency_ms', 'chatter_per_stance']\n"
            "\n"
            "def fmt(v):\n"
            "    if v is None:\n"
            "        return '-'\n"
            "    if isinstance(v, list):\n"
            "        return '/'.join(fmt(x) for x in v)\n"
            "    return '%.4g' % v\n"
            "\n"
            "columns = []\n"
            "for r in runs:\n"
            "    for e in r.estimators:\n"
            "        if e.metrics is None:\n"
            "            print(e.name, 'in', r.name, 'has no metrics.json (run `proprio evaluate`)')\n"
            "            continue\n"
            "        columns.append((f'{e.name} [{r.name}] all', e.metrics['overall']))\n"
            "        for terrain, m in e.metrics.get('terrains', {}).items():\n"
            "            columns.append((f'{e.name} [{r.name}] {terrain}', m))\n"
            "width = max([len(k) for k in KEYS] + [6])\n"
            "for name, m in columns:\n"
            "    print(name)\n"
            "    for k in KEYS:\n"
            "        print('   ', k.ljust(width), fmt(m.get(k)))"),
        new_markdown_cell("## Per segment\n\nEvery terrain segment of `meta.yaml` with its own metrics."),
        new_code_cell(
            "for r in runs:\n"
            "    for e in r.estimators:\n"
            "        if e.metrics is None:\n"
            "            continue\n"
            "        for s in e.metrics['segments']:\n"
            "            print(e.name, s['label'], '[%.1f, %.1f) s' % (s['t_begin'], s['t_end']),\n"
            "                  'z drift %s m/min' % fmt(s['z_drift_rate_m_per_min']),\n"
            "                  'ATE %s m' % fmt(s['ate_m']))"),
        new_code_cell(
            "fig = render.fig_drift_bars(runs)\n"
            "plt.show()"),
    ]
    return new_notebook(cells=cells, metadata={
        "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
        "language_info": {"name": "python"}})


def main(argv):
    check = "--check" in argv
    stale = []
    for name, nb in (("figures.ipynb", figures_notebook()), ("metrics.ipynb", metrics_notebook())):
        for i, cell in enumerate(nb.cells):  # stable ids, so that a rebuild gives the same bytes
            cell["id"] = f"{os.path.splitext(name)[0]}-{i}"
        nbformat.validate(nb)
        text = nbformat.writes(nb) + "\n"
        path = os.path.join(HERE, name)
        if check:
            old = open(path, encoding="utf-8").read() if os.path.isfile(path) else None
            if old != text:
                stale.append(name)
        else:
            tmp = path + ".tmp"
            with open(tmp, "w", encoding="utf-8") as f:
                f.write(text)
            os.replace(tmp, path)
            print("wrote", path)
    if stale:
        print("stale notebooks (run build_notebooks.py):", ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
