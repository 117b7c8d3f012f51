#!/usr/bin/python3
"""Headless renderer of proprio's figures (docs/evaluation.md, "Figures").

    render.py OUT [OUT2 ...] [--out FIGDIR]

reads run folders written by `proprio run` (OUT/run.json names the dataset; OUT/<estimator>/
holds trajectory.csv, legodom.csv, contacts.csv and metrics.json) and writes, as PNG and PDF,
into FIGDIR (default OUT/figures/):

  fig2_accz_grf      the paper's Fig. 2: z specific force of the IMU in the base frame and the
                     vertical ground reaction force per foot, stance phases shaded, rigid vs
                     soft (2 s windows; both terrains from the runs given, from the terrain
                     segments of one mixed run, or from sibling run folders)
  fig3_posvel_<run>  the paper's Fig. 3: x/y/z position and velocity, fused estimate(s) vs raw
                     leg odometry vs ground truth, the whole run and a 2 s zoom
  error_<run>        estimate minus ground truth against time with +-3 sigma bands
  drift_bars         drift per estimator and terrain as bars (from metrics.json)

plus manifest.json: every figure with its files and, per axes, the number of plotted series
(lines), shaded 3-sigma bands and bar groups, so that tests can check what was drawn.

Alignment: every estimate is drawn in the ground-truth world after the *start* alignment of
metrics.json (yaw + translation fitted over the first seconds; drift then reads directly as the
error); errors and their sigma bands are drawn in the estimator's own world axes (rotated back by
that yaw), where the covariance diagonal is expressed.

The figure folder is written atomically: built under a temporary name and renamed into place.
Exit codes: 0 done, 2 bad input (a missing or malformed run folder or dataset), 1 other errors.
Uses only numpy and matplotlib (Debian's python3-numpy and python3-matplotlib).
"""

import argparse
import json
import math
import os
import re
import shutil
import sys
import tempfile

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MAX_POINTS = 20000  # longest line drawn for a whole run (strided), keeps PDFs small
ZOOM_S = 2.0        # the zoom windows of Fig. 2 and Fig. 3 [s]
COLORS = {"truth": "tab:blue", "legodom": "tab:green"}
EST_COLORS = ["tab:purple", "tab:red", "tab:orange", "tab:brown", "tab:pink", "tab:olive"]


class BadInput(Exception):
    """A run folder or dataset that cannot be read (exit code 2)."""


# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------
def read_csv(path, text_columns=()):
    """A proprio CSV as {column: numpy array}; the columns named in text_columns (terrain.csv's
    leg) as arrays of strings, the others as numbers."""
    if not os.path.isfile(path):
        raise BadInput(f"{path}: file not found")
    with open(path, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    if not header or header == [""]:
        raise BadInput(f"{path}:1:1: empty file")
    text = {i for i, name in enumerate(header) if name in text_columns}
    try:
        if text:
            cols = [i for i in range(len(header)) if i not in text]
            data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, usecols=cols)
            words = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, usecols=sorted(text), dtype=str)
            out = {header[i]: data[:, k] for k, i in enumerate(cols)}
            out.update({header[i]: words[:, k] for k, i in enumerate(sorted(text))})
            if data.shape[0] == 0:
                raise BadInput(f"{path}: no rows")
            return out
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as e:
        raise BadInput(f"{path}: {e}") from e
    if data.shape[0] == 0 or data.shape[1] != len(header):
        raise BadInput(f"{path}: expected {len(header)} columns in every row")
    return {name: data[:, i] for i, name in enumerate(header)}


def read_meta(dataset_dir):
    """terrain, segments [(t_begin, t_end, label)], the simulator's ground stiffness where meta.yaml
    gives it (stiffness [(t_begin, t_end, secant_stiffness_npm)]) and R_b_imu from meta.yaml."""
    path = os.path.join(dataset_dir, "meta.yaml")
    if not os.path.isfile(path):
        raise BadInput(f"{path}: file not found")
    text = open(path, encoding="utf-8").read()
    meta = {"terrain": "rigid", "segments": [], "stiffness": [], "q_b_imu": [1.0, 0.0, 0.0, 0.0]}
    try:
        import yaml  # optional: Debian's python3-yaml

        y = yaml.safe_load(text) or {}
        meta["terrain"] = str(y.get("terrain", "rigid"))
        meta["segments"] = [(float(s["t_begin"]), float(s["t_end"]), str(s["label"])) for s in y.get("segments") or []]
        meta["stiffness"] = [(float(s["t_begin"]), float(s["t_end"]), float(s["secant_stiffness_npm"]))
                             for s in y.get("segments") or [] if "secant_stiffness_npm" in s]
        imu = y.get("imu") or {}
        if "rotation_wxyz" in imu:
            meta["q_b_imu"] = [float(v) for v in imu["rotation_wxyz"]]
    except ImportError:
        # The writer's layout (datasets/FORMAT.md): flow-style segments and lists.
        m = re.search(r"^terrain:\s*([A-Za-z_]+)", text, re.M)
        if m:
            meta["terrain"] = m.group(1)
        for s in re.finditer(r"\{([^}]*)\}", text.split("segments:", 1)[1] if "segments:" in text else ""):
            kv = dict(p.split(":", 1) for p in s.group(1).split(",") if ":" in p)
            kv = {k.strip(): v.strip().strip("\"'") for k, v in kv.items()}
            if {"t_begin", "t_end", "label"} <= kv.keys():
                meta["segments"].append((float(kv["t_begin"]), float(kv["t_end"]), kv["label"]))
                if "secant_stiffness_npm" in kv:
                    meta["stiffness"].append((float(kv["t_begin"]), float(kv["t_end"]), float(kv["secant_stiffness_npm"])))
        m = re.search(r"rotation_wxyz:\s*\[([^\]]*)\]", text)
        if m:
            meta["q_b_imu"] = [float(v) for v in m.group(1).split(",")]
    return meta


def quat_to_rot(w, x, y, z):
    """Rotation matrices (N x 3 x 3) of Hamilton quaternions."""
    w, x, y, z = (np.asarray(a, dtype=float) for a in (w, x, y, z))
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    R = np.empty(w.shape + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def yaw_of(w, x, y, z):
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


class Estimator:
    def __init__(self, run, name):
        self.run, self.name = run, name
        self.dir = os.path.join(run.out, name)
        self.traj = read_csv(os.path.join(self.dir, "trajectory.csv"))
        p = os.path.join(self.dir, "legodom.csv")
        self.legodom = read_csv(p) if os.path.isfile(p) else None
        p = os.path.join(self.dir, "contacts.csv")
        self.contacts = read_csv(p) if os.path.isfile(p) else None
        p = os.path.join(self.dir, "metrics.json")
        self.metrics = json.load(open(p, encoding="utf-8")) if os.path.isfile(p) else None
        p = os.path.join(self.dir, "terrain.csv")
        self.terrain = read_csv(p, text_columns=("leg",)) if os.path.isfile(p) else None
        self._start = None

    def start_alignment(self):
        """(yaw [rad], t [m]) mapping the estimate into the truth world: metrics.json's start
        alignment, or the same fit (attitude yaw, mean translation over the first second)."""
        if self._start is None:
            if self.metrics and "alignment" in self.metrics and "start" in self.metrics["alignment"]:
                s = self.metrics["alignment"]["start"]
                self._start = (math.radians(s["rpy_deg"][2]), np.array(s["t_m"], dtype=float))
            else:
                self._start = self._fit_start()
        return self._start

    def _fit_start(self, window_s=1.0):
        gt, tr = self.run.gt, self.traj
        if gt is None:
            return 0.0, np.zeros(3)
        t = gt["t"]
        sel = (t >= max(t[0], tr["t"][0])) & (t <= tr["t"][-1])
        t = t[sel]
        sel2 = t < t[0] + window_s
        tt = t[sel2]
        e = {k: np.interp(tt, tr["t"], tr[k]) for k in ("px", "py", "pz", "qw", "qx", "qy", "qz")}
        g = {k: gt[k][sel][sel2] for k in ("px", "py", "pz", "qw", "qx", "qy", "qz")}
        dyaw = yaw_of(g["qw"], g["qx"], g["qy"], g["qz"]) - yaw_of(e["qw"], e["qx"], e["qy"], e["qz"])
        yaw = math.atan2(np.mean(np.sin(dyaw)), np.mean(np.cos(dyaw)))
        c, s = math.cos(yaw), math.sin(yaw)
        pe = np.stack([e["px"], e["py"], e["pz"]], 1)
        pg = np.stack([g["px"], g["py"], g["pz"]], 1)
        Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        return yaw, np.mean(pg - pe @ Rz.T, axis=0)

    def aligned(self):
        """t, p (N x 3) and v (N x 3) of the estimate in the truth world (start alignment)."""
        yaw, t0 = self.start_alignment()
        c, s = math.cos(yaw), math.sin(yaw)
        Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        p = np.stack([self.traj["px"], self.traj["py"], self.traj["pz"]], 1) @ Rz.T + t0
        v = np.stack([self.traj["vx"], self.traj["vy"], self.traj["vz"]], 1) @ Rz.T
        return self.traj["t"], p, v


class Run:
    def __init__(self, out):
        self.out = os.path.abspath(out)
        self.name = os.path.basename(os.path.normpath(self.out))
        rj = os.path.join(self.out, "run.json")
        if not os.path.isfile(rj):
            raise BadInput(f"{rj}: no run.json: not a run folder written by `proprio run`")
        try:
            self.run_json = json.load(open(rj, encoding="utf-8"))
        except json.JSONDecodeError as e:
            raise BadInput(f"{rj}:{e.lineno}:{e.colno}: not valid JSON: {e.msg}") from e
        if not isinstance(self.run_json, dict) or not isinstance(self.run_json.get("dataset"), str):
            raise BadInput(f"{rj}: expected an object with the key \"dataset\" (a path)")
        d = self.run_json["dataset"]
        self.dataset_dir = d if os.path.isabs(d) else os.path.join(self.out, d)
        self.meta = read_meta(self.dataset_dir)
        self.imu = read_csv(os.path.join(self.dataset_dir, "imu.csv"))
        p = os.path.join(self.dataset_dir, "groundtruth.csv")
        self.gt = read_csv(p) if os.path.isfile(p) else None
        if self.gt is not None and "vx" not in self.gt:
            for k, a in (("vx", "px"), ("vy", "py"), ("vz", "pz")):
                self.gt[k] = np.gradient(self.gt[a], self.gt["t"])
        p = os.path.join(self.dataset_dir, "contacts.csv")
        self.gt_contacts = read_csv(p) if os.path.isfile(p) else None
        names = sorted(n for n in os.listdir(self.out) if os.path.isfile(os.path.join(self.out, n, "trajectory.csv")))
        order = list(self.run_json.get("estimators") or [])
        order = [o if isinstance(o, str) else o.get("name", "") for o in order]
        names.sort(key=lambda n: order.index(n) if n in order else len(order))
        self.estimators = [Estimator(self, n) for n in names]
        if not self.estimators:
            raise BadInput(f"{self.out}: no estimator folders (with trajectory.csv)")

    def segments(self):
        """[(t_begin, t_end, label)] over the log: meta's segments or the whole log."""
        if self.meta["segments"]:
            return self.meta["segments"]
        return [(self.imu["t"][0], self.imu["t"][-1], self.meta["terrain"])]

    def feet(self):
        src = self.gt_contacts if self.gt_contacts is not None else self.estimators[0].contacts
        if src is None:
            return []
        feet = []
        for c in src:
            if "." in c and c.rsplit(".", 1)[0] not in feet:
                feet.append(c.rsplit(".", 1)[0])
        return feet

    def legodom_estimator(self):
        return next((e for e in self.estimators if e.legodom is not None), None)


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------
def stride(n):
    return max(1, int(math.ceil(n / MAX_POINTS)))


def window_mask(t, a, b):
    return (t >= a) & (t <= b)


def shade_flags(ax, t, flag, color="0.85"):
    """Shades the intervals where flag is 1."""
    flag = np.asarray(flag) > 0.5
    if not flag.any():
        return
    edges = np.flatnonzero(np.diff(flag.astype(int))) + 1
    starts = ([0] if flag[0] else []) + [i for i in edges if flag[i]]
    ends = [i for i in edges if not flag[i]] + ([len(flag) - 1] if flag[-1] else [])
    for s, e in zip(starts, ends):
        ax.axvspan(t[s], t[e], color=color, lw=0)


def axes_manifest(fig):
    out = []
    for ax in fig.axes:
        bands = sum(1 for c in ax.collections if c.get_label() == "3 sigma")
        out.append({"title": ax.get_title(), "ylabel": ax.get_ylabel(), "series": len(ax.get_lines()),
                    "bands": bands, "bar_groups": len(ax.containers)})
    return out


class Writer:
    """Saves figures as PNG + PDF into the staging folder and keeps the manifest."""

    def __init__(self, staging):
        self.staging = staging
        self.figures = []
        self.skipped = []

    def save(self, fig, name, notes=()):
        files = []
        for ext in ("png", "pdf"):
            fn = f"{name}.{ext}"
            fig.savefig(os.path.join(self.staging, fn), dpi=110)
            files.append(fn)
        self.figures.append({"name": name, "files": files, "axes": axes_manifest(fig), "notes": list(notes)})
        plt.close(fig)

    def skip(self, name, why):
        self.skipped.append({"name": name, "why": why})


def safe_name(s):
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", s)


# --------------------------------------------------------------------------------------------
# Fig. 2: acc_z and vertical GRF per foot, stance shaded, rigid vs soft
# --------------------------------------------------------------------------------------------
def sibling_runs(runs):
    """Run folders next to the given ones (same parent), for finding the other terrain."""
    seen = {r.out for r in runs}
    found = []
    for r in runs:
        parent = os.path.dirname(r.out)
        for n in sorted(os.listdir(parent)):
            p = os.path.join(parent, n)
            if p not in seen and os.path.isfile(os.path.join(p, "run.json")):
                seen.add(p)
                try:
                    found.append(Run(p))
                except BadInput:
                    pass
    return found


def terrain_cases(runs, labels=("rigid", "soft")):
    """[(label, run, t_begin, t_end)]: a 2 s window in the middle of the first segment of each
    terrain, searching the given runs first and their sibling run folders after."""
    cases = {}
    for pool in (runs, None):
        if pool is None:
            if all(l in cases for l in labels):
                break
            pool = sibling_runs(runs)
        for r in pool:
            for a, b, label in r.segments():
                if label in labels and label not in cases:
                    mid = 0.5 * (a + b)
                    half = min(0.5 * ZOOM_S, 0.5 * (b - a))
                    cases[label] = (label, r, mid - half, mid + half)
    return [cases[l] for l in labels if l in cases]


def fig_accz_grf(runs):
    cases = terrain_cases(runs)
    if not cases:
        return None, ["no rigid or soft segment in the runs"]
    feet = cases[0][1].feet()
    nrows = 1 + len(feet)
    fig, axes = plt.subplots(nrows, len(cases), figsize=(5.5 * len(cases), 1.5 + 1.4 * nrows), sharex="col",
                             squeeze=False)
    notes = []
    if len(cases) < 2:
        notes.append(f"only {cases[0][0]} terrain found: no {'soft' if cases[0][0] == 'rigid' else 'rigid'} comparison")
    for c, (label, r, a, b) in enumerate(cases):
        # z specific force in the base frame: a_b = R_b_imu a_imu.
        R = quat_to_rot(*r.meta["q_b_imu"])
        m = window_mask(r.imu["t"], a, b)
        acc = np.stack([r.imu["acc_x"][m], r.imu["acc_y"][m], r.imu["acc_z"][m]], 1) @ R.T
        ax = axes[0, c]
        ax.plot(r.imu["t"][m], acc[:, 2], color="k", lw=0.8, label="IMU")
        ax.set_title(f"{label}: {r.name}")
        ax.set_ylabel("$f_z^b$ [m/s$^2$]")
        est = next((e for e in r.estimators if e.contacts is not None), None)
        for i, foot in enumerate(feet):
            ax = axes[1 + i, c]
            gc = r.gt_contacts
            if gc is not None and f"{foot}.contact" in gc:
                mg = window_mask(gc["t"], a, b)
                shade_flags(ax, gc["t"][mg], gc[f"{foot}.contact"][mg])
                ax.plot(gc["t"][mg], gc[f"{foot}.fz"][mg], color=COLORS["truth"], lw=0.9, label="true $F_z^w$")
            elif est is not None:
                me = window_mask(est.contacts["t"], a, b)
                shade_flags(ax, est.contacts["t"][me], est.contacts[f"{foot}.alpha"][me])
            if est is not None and f"{foot}.force" in est.contacts:
                me = window_mask(est.contacts["t"], a, b)
                ax.plot(est.contacts["t"][me], est.contacts[f"{foot}.force"][me], color=EST_COLORS[0], lw=0.9,
                        label=f"{est.name} $|\\hat F|$")
            ax.set_ylabel(f"{foot} [N]")
            if i == 0 and c == len(cases) - 1:
                ax.legend(loc="upper right", fontsize=7)
        axes[-1, c].set_xlabel("t [s]")
    fig.suptitle("Specific force and vertical GRF per foot (stance shaded: true contact)")
    fig.tight_layout()
    return fig, notes


# --------------------------------------------------------------------------------------------
# Fig. 3: position and velocity, fused vs leg odometry vs truth, whole run and 2 s zoom
# --------------------------------------------------------------------------------------------
def legodom_series(run):
    """t, p (integrated from the ground-truth start), v of the raw leg odometry, rotated by the
    start yaw of its estimator into the truth world."""
    e = run.legodom_estimator()
    if e is None:
        return None
    lo = e.legodom
    yaw, _ = e.start_alignment()
    c, s = math.cos(yaw), math.sin(yaw)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    v = np.stack([lo["vx_w"], lo["vy_w"], lo["vz_w"]], 1) @ Rz.T
    t = lo["t"]
    dt = np.diff(t)[:, None]
    p = np.vstack([np.zeros((1, 3)), np.cumsum(0.5 * (v[1:] + v[:-1]) * dt, axis=0)])
    if run.gt is not None:
        p0 = np.array([np.interp(t[0], run.gt["t"], run.gt[k]) for k in ("px", "py", "pz")])
    else:
        _, pe, _ = e.aligned()
        p0 = pe[0]
    return t, p + p0, v


def zoom_window(t0, t1):
    """[30, 32] s after the start as in the paper when the run is long enough, else the middle."""
    if t1 - t0 >= 32.0:
        return t0 + 30.0, t0 + 32.0
    mid = 0.5 * (t0 + t1)
    return mid - 0.5 * ZOOM_S, mid + 0.5 * ZOOM_S


def fig_posvel(run):
    fig, axes = plt.subplots(3, 3, figsize=(13, 8), squeeze=False)
    series = []  # (label, color, t, p, v), drawn in this order: the truth ends on top
    lo = legodom_series(run)
    if lo is not None:
        series.append(("leg odometry", COLORS["legodom"], lo[0], lo[1], lo[2]))
    for i, e in enumerate(run.estimators):
        t, p, v = e.aligned()
        series.append((e.name, EST_COLORS[i % len(EST_COLORS)], t, p, v))
    if run.gt is not None:
        g = run.gt
        series.append(("truth", COLORS["truth"], g["t"], np.stack([g["px"], g["py"], g["pz"]], 1),
                       np.stack([g["vx"], g["vy"], g["vz"]], 1)))
    t0 = max(s[2][0] for s in series)
    t1 = min(s[2][-1] for s in series)
    za, zb = zoom_window(t0, t1)
    for col, axis in enumerate("xyz"):
        for label, color, t, p, v in series:
            k = stride(len(t))
            axes[0, col].plot(t[::k], p[::k, col], color=color, lw=0.8, label=label)
            axes[1, col].plot(t[::k], v[::k, col], color=color, lw=0.6, label=label)
            m = window_mask(t, za, zb)
            axes[2, col].plot(t[m], v[m, col], color=color, lw=0.9, label=label)
        axes[0, col].set_title(f"{axis}")
        axes[0, col].set_ylabel(f"$p_{axis}$ [m]")
        axes[1, col].set_ylabel(f"$v_{axis}$ [m/s]")
        axes[2, col].set_ylabel(f"$v_{axis}$ [m/s] (zoom)")
        axes[2, col].set_xlabel("t [s]")
        for r in (0, 1):
            axes[r, col].axvspan(za, zb, color="0.9", lw=0)
    axes[0, 2].legend(loc="best", fontsize=7)
    fig.suptitle(f"{run.name}: position and velocity in the ground-truth world (start alignment), "
                 f"{za - t0:.0f}-{zb - t0:.0f} s zoomed")
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------------------------
# Error against time with 3 sigma bands
# --------------------------------------------------------------------------------------------
def error_series(e):
    """t, position error, velocity error (estimator world axes) and their 1-sigma (or None), at
    the ground-truth stamps inside the estimate's span."""
    g, tr = e.run.gt, e.traj
    t = g["t"]
    m = (t >= tr["t"][0]) & (t <= tr["t"][-1])
    t = t[m]
    yaw, t_al = e.start_alignment()
    c, s = math.cos(yaw), math.sin(yaw)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    pe = np.stack([np.interp(t, tr["t"], tr[k]) for k in ("px", "py", "pz")], 1)
    ve = np.stack([np.interp(t, tr["t"], tr[k]) for k in ("vx", "vy", "vz")], 1)
    pg = np.stack([g[k][m] for k in ("px", "py", "pz")], 1)
    vg = np.stack([g[k][m] for k in ("vx", "vy", "vz")], 1)
    # Errors in the truth world, rotated back into the estimator's world: Rz^T (S(p) - p_gt).
    ep = (pe @ Rz.T + t_al - pg) @ Rz
    ev = (ve @ Rz.T - vg) @ Rz
    sp = np.sqrt(np.stack([np.interp(t, tr["t"], tr[k]) for k in ("var_px", "var_py", "var_pz")], 1)) \
        if "var_px" in tr else None
    sv = np.sqrt(np.stack([np.interp(t, tr["t"], tr[k]) for k in ("var_vx", "var_vy", "var_vz")], 1)) \
        if "var_vx" in tr else None
    return t, ep, ev, sp, sv


def fig_error(run):
    fig, axes = plt.subplots(2, 3, figsize=(13, 6), sharex=True, squeeze=False)
    for i, e in enumerate(run.estimators):
        t, ep, ev, sp, sv = error_series(e)
        k = stride(len(t))
        color = EST_COLORS[i % len(EST_COLORS)]
        for col in range(3):
            for row, (err, sig) in enumerate(((ep, sp), (ev, sv))):
                ax = axes[row, col]
                ax.plot(t[::k], err[::k, col], color=color, lw=0.7, label=e.name)
                if sig is not None:
                    ax.fill_between(t[::k], -3 * sig[::k, col], 3 * sig[::k, col], color=color, alpha=0.18, lw=0,
                                    label="3 sigma")
    for col, axis in enumerate("xyz"):
        axes[0, col].set_title(axis)
        axes[0, col].set_ylabel(f"$\\delta p_{axis}$ [m]")
        axes[1, col].set_ylabel(f"$\\delta v_{axis}$ [m/s]")
        axes[1, col].set_xlabel("t [s]")
    axes[0, 2].legend(loc="best", fontsize=7)
    fig.suptitle(f"{run.name}: estimate minus truth (start alignment; estimator world axes), "
                 "shaded +-3 sigma from the covariance diagonal")
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------------------------
# What ground the robot walked on: the terrain-aware estimators' stiffness per foot and stance
# --------------------------------------------------------------------------------------------
SEGMENT_COLORS = {"rigid": "0.93", "soft": "#f6dcc3", "mixed": "#e3e9f5"}


def fig_terrain(run):
    """Per terrain-aware estimator, the secant stiffness of every stance (terrain.csv) over time,
    one marker series per foot, log scale, with the dataset's terrain segments shaded; None when
    no estimator of the run wrote terrain.csv."""
    ests = [e for e in run.estimators if e.terrain is not None and len(e.terrain.get("t_touchdown", [])) > 0]
    if not ests:
        return None
    fig, axes = plt.subplots(len(ests), 1, figsize=(11, 2.8 * len(ests) + 0.6), sharex=True, squeeze=False)
    feet = run.feet()
    for ax, e in zip(axes[:, 0], ests):
        for a, b, label in run.segments():
            ax.axvspan(a, b, color=SEGMENT_COLORS.get(label, "0.9"), lw=0, zorder=0)
            ax.text(0.5 * (a + b), 1.0, label, transform=ax.get_xaxis_transform(), ha="center", va="bottom",
                    fontsize=7, color="0.35")
        tr = e.terrain
        mid = 0.5 * (tr["t_touchdown"] + tr["t_liftoff"])
        names = feet + sorted(set(tr["leg"]) - set(feet))
        for li, name in enumerate(names):
            sel = (tr["leg"] == name) & (tr["samples"] >= 10)
            if not np.any(sel):
                continue
            ax.semilogy(mid[sel], tr["secant_stiffness_npm"][sel], ".", ms=3, color=EST_COLORS[li % len(EST_COLORS)],
                        label=name)
        for i, (a, b, k) in enumerate(run.meta.get("stiffness", [])):
            ax.plot([a, b], [k, k], "--", color="0.2", lw=1.0, label="simulator (secant at the mean load)" if i == 0 else None)
        ax.set_ylabel("secant stiffness [N/m]")
        ax.set_title(e.name, fontsize=9, loc="left")
        ax.legend(loc="upper right", fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("t [s] (stance midpoints)")
    fig.suptitle(f"{run.name}: the ground under each foot, as the terrain-aware estimators estimated it "
                 "(terrain segments of meta.yaml shaded)")
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------------------------
# Drift per estimator and terrain
# --------------------------------------------------------------------------------------------
def fig_drift_bars(runs):
    rows = []  # (estimator label, terrain, metric set)
    multi = {}
    for r in runs:
        for e in r.estimators:
            multi.setdefault(e.name, set()).add(r.name)
    for r in runs:
        for e in r.estimators:
            if not e.metrics:
                continue
            label = e.name if len(multi[e.name]) == 1 else f"{e.name} [{r.name}]"
            for terrain, m in (e.metrics.get("terrains") or {}).items():
                rows.append((label, terrain, m))
    if not rows:
        return None
    labels = list(dict.fromkeys(r[0] for r in rows))
    terrains = list(dict.fromkeys(r[1] for r in rows))

    def per_min(m, key):
        d = m.get("duration_s") or 0.0
        v = m.get(key)
        return float("nan") if v is None or d <= 0 else 60.0 * v / d

    metrics = [("|z drift rate| [m/min]", lambda m: abs(m["z_drift_rate_m_per_min"])
                if m.get("z_drift_rate_m_per_min") is not None else float("nan")),
               ("xy drift per minute [m/min]", lambda m: per_min(m, "xy_drift_m")),
               ("ATE (yaw + translation) [m]", lambda m: m["ate_m"] if m.get("ate_m") is not None else float("nan"))]
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.5 * len(metrics), 3.8), squeeze=False)
    width = 0.8 / len(labels)
    x = np.arange(len(terrains))
    for a, (title, get) in enumerate(metrics):
        ax = axes[0, a]
        for i, lab in enumerate(labels):
            vals = []
            for ter in terrains:
                m = next((r[2] for r in rows if r[0] == lab and r[1] == ter), None)
                vals.append(get(m) if m is not None else float("nan"))
            ax.bar(x + (i - 0.5 * (len(labels) - 1)) * width, np.nan_to_num(vals), width,
                   color=EST_COLORS[i % len(EST_COLORS)], label=lab)
        ax.set_xticks(x)
        ax.set_xticklabels(terrains)
        ax.set_title(title)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Drift per estimator and terrain (metrics.json: start alignment)")
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------------------------
def pixel_std(png_path):
    import matplotlib.image as mpimg

    img = mpimg.imread(png_path)
    return float(np.std(img[..., :3]))


def render(run_dirs, figdir):
    runs = [Run(d) for d in run_dirs]
    figdir = os.path.abspath(figdir)
    parent = os.path.dirname(figdir)
    os.makedirs(parent, exist_ok=True)
    staging = tempfile.mkdtemp(prefix=".figures-", dir=parent)
    try:
        w = Writer(staging)
        fig, notes = fig_accz_grf(runs)
        if fig is None:
            w.skip("fig2_accz_grf", "; ".join(notes))
        else:
            w.save(fig, "fig2_accz_grf", notes)
        for r in runs:
            w.save(fig_posvel(r), f"fig3_posvel_{safe_name(r.name)}")
            if r.gt is not None:
                w.save(fig_error(r), f"error_{safe_name(r.name)}")
            else:
                w.skip(f"error_{safe_name(r.name)}", "the dataset has no ground truth")
            fig = fig_terrain(r)
            if fig is None:
                w.skip(f"terrain_{safe_name(r.name)}", "no terrain-aware estimator (terrain.csv) in the run")
            else:
                w.save(fig, f"terrain_{safe_name(r.name)}")
        fig = fig_drift_bars(runs)
        if fig is None:
            w.skip("drift_bars", "no metrics.json (run `proprio evaluate` first)")
        else:
            w.save(fig, "drift_bars")
        for f in w.figures:
            f["png_pixel_std"] = pixel_std(os.path.join(staging, f["files"][0]))
        manifest = {"runs": [r.out for r in runs], "figures": w.figures, "skipped": w.skipped,
                    "alignment": "start (yaw + translation over the first seconds; metrics.json alignment.start)"}
        with open(os.path.join(staging, "manifest.json"), "w", encoding="utf-8") as f:
            json.dump(manifest, f, indent=2)
            f.write("\n")
        # Replace the figure folder in one rename (an older one is moved aside first).
        old = None
        if os.path.exists(figdir):
            old = tempfile.mkdtemp(prefix=".figures-old-", dir=parent)
            os.rename(figdir, os.path.join(old, "figures"))
        os.rename(staging, figdir)
        if old:
            shutil.rmtree(old, ignore_errors=True)
        return manifest
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="run folders written by `proprio run`")
    ap.add_argument("--out", help="figure folder (default: FIRST_RUN/figures)")
    args = ap.parse_args(argv)
    figdir = args.out or os.path.join(args.runs[0], "figures")
    try:
        manifest = render(args.runs, figdir)
    except BadInput as e:
        print(f"render.py: error: {e}", file=sys.stderr)
        return 2
    for f in manifest["figures"]:
        print(f"  {f['name']}: " + ", ".join(f["files"]))
    for s in manifest["skipped"]:
        print(f"  {s['name']}: skipped ({s['why']})")
    print(f"wrote {len(manifest['figures'])} figures to {os.path.abspath(figdir)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
