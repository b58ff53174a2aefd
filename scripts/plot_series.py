#!/usr/bin/python3
"""Plot the time series and field snapshots of a transient ngf run (case.mode = "transient" or
"transient-to-steady"; see docs/output.md, /series).

Usage:
  scripts/plot_series.py RESULT [--out DIR] [--x time|travel] [--log-time]
                         [--frames] [--gif] [--every K] [--fps N] [--dpi N]

  RESULT       a result directory (holding <case>.h5 and summary.json) or the .h5 file itself
  --out DIR    where the figures go; default RESULT-plots beside the result directory (files in
               the result directory itself would make the next `ngf run` into it refuse it)
  --x travel   abscissa = the accumulated travel of the driving wall (/series/wall_travel: rad
               for the split-bottom cell and the annulus, m for planar shear) instead of time;
               without /series/wall_travel a warning and time
  --log-time   one curve per stage, against the time (or travel) since the start of its stage,
               on a log axis (symlog: the stage's first entry sits at 0 at the left edge); for
               a run of one stage simply a log time axis.  Without it: one curve over the whole
               run on a linear axis, stage boundaries as vertical lines, stages named on top
  --frames     DIR/frames/frame_0000.png ...: every K-th snapshot and the last one (so
               len(range(0, nt, K)) frames, one more when (nt - 1) % K != 0); stale
               frame_*.png of an earlier call are removed first
  --gif        DIR/frames.gif, the same frames animated (matplotlib.animation.PillowWriter,
               --fps frames per second, default 5); without --frames only the GIF
  --every K    frame stride (default 1: every snapshot)
  --dpi N      resolution of every image (default 100)

  A start-up from rest has log-spaced output times: read it with --log-time.  A protocol of
  steps reads best in both: the default shows the sequence, --log-time overlays the
  relaxations of the stages (one colour each, the legend giving the drive of each stage).

Figures (9 in wide; PANEL_H = 1.65 in per series panel):
  series.png   one panel per quantity, sharing the abscissa: the scheduled drives
               (/series/drive_<key>, pressure_P_top, geometry_theta_deg) when present; the wall
               travel (time axis only; per stage with --log-time); the scene's load
               (split-bottom: the torque on the driven disk + shaft and minus the torque on the
               still ring + wall, N m, which meet at a steady state; annulus: torque per
               height; planar shear: wall shear stress; chute: the flow rate first); the wall
               stress ratio, max g and the flow rate (1D); steady_measure on a log axis, with
               solver.ss_tol dotted when the run looks for a steady state.  Other 1D series of
               the file get panels of their own; a series constant over the run is a note under
               the figure instead of a panel.  A y axis is logarithmic where the values are
               positive and span more than a factor 20.  Stars: early stops (steady state
               detected, arrest).  Linear abscissa: every other stage shaded, a dashed line at
               each stage start, the stages named on top.
  band.png     split-bottom only: the erf fit of the shear band, R_c (with R_S, R_shaft and the
               final state's fit from summary.json) and delta in mm, and the dome height when the
               file has /series/dome_height ((nt) or (nt, k) with attribute r_over_R_S; the
               final values of summary.json dome_height_m drawn grey); entries without a fit (0)
               are skipped, fits with R_c outside [R_shaft, R_out] are open triangles on the edge
               of the R_c panel; both counted in a note.
  frames       2D: omega/omega0 over (r, z) in mm, fixed colour range 0..1 (blue still, white the
               band, red rotating), contours 0.1 ... 0.9, the shaft and R_S as in
               scripts/plot_fields.py; omega0 = the scheduled drive at that entry when
               /series/drive_omega0 is present (its largest value while the drive is at rest),
               else the root attribute w_wall.  1D: w / (the scheduled wall speed, else
               w_wall) and g against the position, fixed axes over all frames, the final state
               (/fields) dashed grey.  Under either a strip of the load against time with the
               current entry marked.  Title: t, stage, the kind of entry and its number.  All
               frames have the same size, 8 x 4.5 in at --dpi (800 x 450 px by default).

Works with and without the stage datasets of a protocol run (/series/stage, /series/entry,
/series/wall_travel, /series/drive_*, /stages and "stages" in summary.json): without them the run
is one stage and every entry an output time (the last one of a transient-to-steady run that
ended steady counts as the early stop).

Exit status: 0 on success, 2 on a bad input (a steady result without /series, a missing or
unreadable file, no snapshots for --frames / --gif) or bad usage, with one line on stderr.
The script runs with Debian's /usr/bin/python3 (numpy, matplotlib, h5py; PIL for --gif).
"""
import argparse
import glob
import json
import math
import os
import sys
import warnings

import numpy as np
import h5py

matplotlib = plt = Line2D = Rectangle = None     # imported by use_matplotlib(), after the input
                                                # checks: errors are reported fast

PROG = "plot_series"
MM = 1e3
CMAP = "RdBu_r"                    # as scripts/plot_fields.py: 0 blue (still), 1 red (rotating)
SHAFT_COLOUR = "#7d8fab"
SHAFT_EDGE = "#3e4a5c"
PLATE_COLOUR = "#4d4d4d"
LEVELS = (0.1, 0.3, 0.5, 0.7, 0.9)
FRAME_SIZE = (8.0, 4.5)            # inches; every frame the same size (the GIF needs it)
PANEL_H = 1.65                     # inches per series panel
ENTRY_KINDS = {0: "output", 1: "stage start", 2: "stage end", 3: "early stop"}
META = {"time", "stage", "entry", "wall_travel", "w", "g", "R_c", "delta", "dome_height"}
DRIVE_PREFIXES = ("drive_", "pressure_", "geometry_")
SPEED_DRIVES = ("drive_omega0", "drive_wall_speed", "drive_inner_speed")
DRIVE_LABELS = {
    "drive_omega0": r"$\omega_0$",
    "drive_wall_speed": "wall speed",
    "drive_wall_stress": "wall stress",
    "drive_inner_speed": "inner wall speed",
    "drive_inner_torque": "inner torque",
    "pressure_P_top": r"$P_\mathrm{top}$",
    "geometry_theta_deg": r"inclination $\theta$",
}
SHORT_DRIVE = {"drive_omega0": "ω0", "drive_wall_speed": "v_wall", "drive_wall_stress": "τ_wall",
               "drive_inner_speed": "Ω_i", "drive_inner_torque": "T_i", "pressure_P_top": "P_top",
               "geometry_theta_deg": "θ"}
LABELS = {
    "wall_stress_ratio": r"wall stress ratio $\tau_w/P$",
    "wall_shear_stress": r"wall shear stress $\tau_w$",
    "max_g": r"max $g$",
    "flow_rate": "flow rate $Q$",
    "torque_per_height": "torque per height",
    "steady_measure": r"steady measure",
}
# the scene's series panels: (title, [(series, legend label or None, sign, line style)])
SCENE_PANELS = {
    "split_bottom": [
        ("torque", [("torque_drive", "on the driven disk + shaft", 1.0, "-"),
                    ("torque_still", "minus on the still ring + wall", -1.0, "--")]),
        ("max_g", [("max_g", None, 1.0, "-")]),
    ],
    "annular": [
        ("torque_per_height", [("torque_per_height", None, 1.0, "-")]),
        ("wall_stress_ratio", [("wall_stress_ratio", None, 1.0, "-")]),
        ("max_g", [("max_g", None, 1.0, "-")]),
        ("flow_rate", [("flow_rate", None, 1.0, "-")]),
        ("wall_shear_stress", []),     # = wall_stress_ratio x P: not drawn
    ],
    "planar_shear": [
        ("wall_shear_stress", [("wall_shear_stress", None, 1.0, "-")]),
        ("wall_stress_ratio", [("wall_stress_ratio", None, 1.0, "-")]),
        ("max_g", [("max_g", None, 1.0, "-")]),
        ("flow_rate", [("flow_rate", None, 1.0, "-")]),
    ],
}
SCENE_PANELS["chute"] = [          # gravity-driven: the flow rate is the response
    ("flow_rate", [("flow_rate", None, 1.0, "-")]),
    ("max_g", [("max_g", None, 1.0, "-")]),
    ("wall_shear_stress", [("wall_shear_stress", None, 1.0, "-")]),
    ("wall_stress_ratio", [("wall_stress_ratio", None, 1.0, "-")]),
]
LOAD_SERIES = {"split_bottom": "torque_drive", "annular": "torque_per_height",
               "planar_shear": "wall_shear_stress", "chute": "flow_rate"}


def use_matplotlib():
    global matplotlib, plt, Line2D, Rectangle
    import matplotlib as mpl
    mpl.use("Agg")
    import matplotlib.pyplot as pyplot
    from matplotlib.lines import Line2D as line2d
    from matplotlib.patches import Rectangle as rectangle
    matplotlib, plt, Line2D, Rectangle = mpl, pyplot, line2d, rectangle


class Fail(Exception):
    """A user-facing error: one line on stderr, exit status 2."""


def warn(msg):
    print(f"{PROG}: warning: {msg}", file=sys.stderr)


def attr(obj, name, default=None):
    """An HDF5 attribute as a plain Python str / number (default if absent)."""
    if name not in obj.attrs:
        return default
    val = obj.attrs[name]
    if isinstance(val, np.ndarray) and val.size == 1:
        val = val.reshape(()).item()
    if isinstance(val, np.generic):
        val = val.item()
    if isinstance(val, bytes):
        val = val.decode()
    return val


def finite(x):
    """x as a float if it is a finite number, else None."""
    if isinstance(x, bool) or x is None:
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def fmt(v, digits=4):
    return f"{v:.{digits}g}"


# ----------------------------------------------------------------------------------------------
# reading a result


def find_h5(result):
    """The result file of RESULT (a directory or an .h5 file), and the directory holding it."""
    if not os.path.exists(result):
        raise Fail(f"{result}: no such file or directory")
    if os.path.isfile(result):
        return result, os.path.dirname(os.path.abspath(result))
    d = result
    err = os.path.join(d, "error.json")
    if os.path.isfile(err):
        msg = ""
        try:
            with open(err) as fh:
                e = json.load(fh)
            msg = f": {e.get('error', '')} error: {e.get('message', '')}"
        except (OSError, ValueError, AttributeError):
            pass
        raise Fail(f"{d}: the error record of a failed run{msg}")
    case = None
    sp = os.path.join(d, "summary.json")
    if os.path.isfile(sp):
        try:
            with open(sp) as fh:
                case = json.load(fh).get("case")
        except (OSError, ValueError, AttributeError):
            case = None
    if case and os.path.isfile(os.path.join(d, f"{case}.h5")):
        return os.path.join(d, f"{case}.h5"), os.path.abspath(d)
    cands = [p for p in sorted(glob.glob(os.path.join(d, "*.h5")))
             if os.path.basename(p) not in ("check_fields.h5", "onset.h5")]
    if len(cands) == 1:
        return cands[0], os.path.abspath(d)
    if not cands:
        if os.path.isfile(os.path.join(d, "series.csv")):
            raise Fail(f"{d}: a series directory (series.csv); give one member's directory")
        raise Fail(f"{d}: no result file (<case>.h5) in this directory")
    raise Fail(f"{d}: {len(cands)} .h5 files and no summary.json naming the case; give the file")


def read_summary(rdir, h5path):
    sp = os.path.join(rdir, "summary.json")
    if not os.path.isfile(sp):
        return {}
    try:
        with open(sp) as fh:
            s = json.load(fh)
    except (OSError, ValueError) as e:
        warn(f"{sp}: unreadable ({e}); stage names and the steady band fit not used")
        return {}
    if not isinstance(s, dict):
        return {}
    return s


def read_case(f):
    """The resolved case of the file (/case) as a dict, {} when unreadable."""
    if "case" not in f:
        return {}
    try:
        import tomllib
        text = f["case"].asstr()[()]
        return tomllib.loads(text)
    except Exception:  # an old python or an odd text: the case is only used for ss_tol and t0
        return {}


def vec(f, path, nt, where):
    """A 1D dataset of length nt (None if absent, a warning if its shape is wrong)."""
    if path not in f:
        return None
    ds = f[path]
    if not isinstance(ds, h5py.Dataset):
        return None
    a = np.asarray(ds[()], dtype=float)
    if a.ndim == 2 and a.shape[0] == nt and path.endswith("dome_height"):
        return a
    a = a.ravel() if a.ndim <= 1 else a
    if a.shape != (nt,):
        warn(f"{where}: /{path} has shape {a.shape}, expected ({nt},); not used")
        return None
    return a


def unit_of(f, path):
    return str(attr(f[path], "unit", "") or "") if path in f else ""


def load(result, want_snapshots):
    path, rdir = find_h5(result)
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise Fail(f"{path}: not an HDF5 file")
    with f:
        if "fields" not in f or "grid" not in f:
            raise Fail(f"{path}: not an ngf result (no /fields, /grid)")
        mode = str(attr(f, "mode", "") or "")
        if "series" not in f or "series/time" not in f:
            if mode == "steady" or not mode:
                raise Fail(f"{path}: a steady result has no time series (/series); run with "
                           "--set case.mode='\"transient\"' or '\"transient-to-steady\"'")
            raise Fail(f"{path}: no /series/time (mode {mode})")
        t = np.asarray(f["series/time"][()], dtype=float).ravel()
        nt = t.size
        if nt == 0:
            raise Fail(f"{path}: /series/time is empty")
        d = {"path": path, "rdir": rdir, "stem": os.path.splitext(os.path.basename(path))[0],
             "t": t, "nt": nt, "mode": mode}
        for key in ("scene", "state", "w_name", "w_unit", "top", "coordinate", "geometry"):
            d[key] = str(attr(f, key, "") or "")
        for key in ("w_wall", "R_S", "R_shaft", "R_out", "H", "P_top", "mu_s"):
            d[key] = finite(attr(f, key))
        d["summary"] = read_summary(rdir, path)
        d["case"] = read_case(f)
        d["name"] = str(d["summary"].get("case") or d["case"].get("case", {}).get("name")
                        or d["stem"])
        d["two_d"] = "grid/r_faces" in f
        # stage bookkeeping (protocol runs); defaults for files without it
        stage = vec(f, "series/stage", nt, path)
        entry = vec(f, "series/entry", nt, path)
        d["has_stages"] = stage is not None
        d["stage"] = np.zeros(nt, dtype=int) if stage is None else np.rint(stage).astype(int)
        if entry is None:
            entry = np.zeros(nt)
            if mode == "transient-to-steady" and d["state"] in ("steady", "arrested"):
                entry[-1] = 3      # today's files: the last entry is the state before the polish
        d["entry"] = np.rint(entry).astype(int)
        d["travel"] = vec(f, "series/wall_travel", nt, path)
        d["travel_unit"] = unit_of(f, "series/wall_travel")
        # scalar series: the scene's and any other 1D series; drives apart
        d["scalars"], d["units"], d["drives"] = {}, {}, {}
        for name in f["series"]:
            if name in META:
                continue
            a = vec(f, f"series/{name}", nt, path)
            if a is None or a.ndim != 1:
                continue
            d["units"][name] = unit_of(f, f"series/{name}")
            if name.startswith(DRIVE_PREFIXES):
                d["drives"][name] = a
            else:
                d["scalars"][name] = a
        for name in ("R_c", "delta", "dome_height"):
            a = vec(f, f"series/{name}", nt, path)
            if a is not None:
                d[name] = a
                d["units"][name] = unit_of(f, f"series/{name}")
        if "series/dome_height" in f:
            ds = f["series/dome_height"]
            d["dome_labels"] = attr(ds, "r_over_R_S")
        d["stages"] = read_stages(f, d)
        # grid and snapshots
        if d["two_d"]:
            for key, p in (("rf", "grid/r_faces"), ("zf", "grid/z_faces"),
                           ("rc", "grid/r_centres"), ("zc", "grid/z_centres")):
                if p not in f:
                    raise Fail(f"{path}: not a complete 2D ngf result (no /{p})")
                d[key] = np.asarray(f[p][()], dtype=float).ravel()
            shape = (nt, d["zc"].size, d["rc"].size)
        else:
            for key, p in (("xc", "grid/centres"), ("xf", "grid/faces")):
                if p not in f:
                    raise Fail(f"{path}: not a complete 1D ngf result (no /{p})")
                d[key] = np.asarray(f[p][()], dtype=float).ravel()
            shape = (nt, d["xc"].size)
        d["final_w_norm"] = (np.asarray(f["fields/w_norm"][()], dtype=float)
                             if "fields/w_norm" in f else None)
        d["final_g"] = np.asarray(f["fields/g"][()], dtype=float) if "fields/g" in f else None
        d["has_snapshots"] = "series/w" in f and "series/g" in f
        if want_snapshots:
            if not d["has_snapshots"]:
                raise Fail(f"{path}: no snapshots (/series/w, /series/g) for --frames / --gif; "
                           "rerun with --set output.snapshots=true")
            for key in ("w", "g"):
                ds = f[f"series/{key}"]
                if ds.shape != shape:
                    raise Fail(f"{path}: /series/{key} has shape {ds.shape}, expected {shape}")
    if want_snapshots:
        # the snapshots are read frame by frame: the file stays open until run() closes it
        d["_file"] = h5py.File(path, "r")
        d["snap_w"] = d["_file"]["series/w"]
        d["snap_g"] = d["_file"]["series/g"]
    return d


def read_stages(f, d):
    """One dict per stage: index, name, start, end, end_reason, time_to_steady (None unknown)."""
    t, stage = d["t"], d["stage"]
    n = int(stage.max()) + 1 if stage.size else 1
    summ = d["summary"].get("stages")
    summ = summ if isinstance(summ, list) else []
    grp = f["stages"] if "stages" in f and isinstance(f["stages"], h5py.Group) else None

    def from_group(name, k):
        if grp is None or name not in grp:
            return None
        a = np.asarray(grp[name][()]).ravel()
        return a[k] if k < a.size else None

    n = max(n, len(summ))
    out = []
    for k in range(n):
        s = summ[k] if k < len(summ) and isinstance(summ[k], dict) else {}
        idx = np.flatnonzero(stage == k)
        start = finite(from_group("start_s", k))
        start = start if start is not None else finite(s.get("start_s"))
        end = finite(from_group("end_s", k))
        end = end if end is not None else finite(s.get("end_s"))
        if start is None:
            start = float(t[idx].min()) if idx.size else None
        if end is None:
            end = float(t[idx].max()) if idx.size else None
        tts = finite(from_group("time_to_steady_s", k))
        tts = tts if tts is not None else finite(s.get("time_to_steady_s"))
        if tts is not None and tts < 0:
            tts = None
        name = s.get("name")
        gname = from_group("name", k)
        if not name and gname is not None:
            name = gname.decode() if isinstance(gname, bytes) else str(gname)
        reason = str(s.get("end_reason") or "")
        if not reason and not d["has_stages"]:
            if d["mode"] == "transient-to-steady" and d["state"] in ("steady", "arrested"):
                reason = "steady" if d["state"] == "steady" else "arrest"
        out.append({"index": k, "name": str(name) if name else "", "start": start, "end": end,
                    "end_reason": reason, "time_to_steady": tts, "idx": idx})
    return out


# ----------------------------------------------------------------------------------------------
# the abscissa and the stages


class Axis:
    """The abscissa of the series figures: groups of entry indices with their x values."""

    def __init__(self, d, use_travel, log_time):
        self.d = d
        self.travel = use_travel and d["travel"] is not None
        if use_travel and d["travel"] is None:
            warn(f"{d['path']}: no /series/wall_travel (written by protocol runs); "
                 "plotting against time")
        self.log = log_time
        raw = d["travel"] if self.travel else d["t"]
        self.raw = raw
        self.groups = []           # (stage dict or None, indices, x)
        if log_time:
            for s in d["stages"]:
                idx = s["idx"]
                if not idx.size:
                    continue
                if self.travel:
                    x = np.abs(raw[idx] - raw[idx[0]])
                else:
                    x0 = s["start"] if s["start"] is not None else raw[idx[0]]
                    x = np.maximum(raw[idx] - x0, 0.0)
                self.groups.append((s, idx, x))
            pos = np.concatenate([g[2][g[2] > 0] for g in self.groups]) if self.groups else []
            xmax = max(float(np.max(g[2])) for g in self.groups) if self.groups else 1.0
            self.linthresh = float(np.min(pos)) if len(pos) else 1.0
            self.linthresh = max(self.linthresh, 1e-9 * max(xmax, 1e-300))
            self.xlim = (0.0, xmax if xmax > 0 else 1.0)
        else:
            idx = np.arange(d["nt"])
            self.groups.append((None, idx, raw))
            lo, hi = float(np.nanmin(raw)), float(np.nanmax(raw))
            hi = hi if hi > lo else lo + 1.0
            self.xlim = (lo, hi + 0.01 * (hi - lo))     # room for the marker of the last entry
        self.per_stage = log_time and len(self.groups) > 1

    def label(self):
        unit = self.d["travel_unit"] or ("rad" if self.d["geometry"] == "axisymmetric" else "m")
        if self.travel:
            what = "wall travel"
            if self.log:
                return f"|{what}| since the start of the stage ({unit})"
            return f"accumulated {what} ({unit})"
        if self.log:
            if len(self.d["stages"]) > 1:
                return r"$t - t_\mathrm{stage\ start}$ (s)"
            return "t (s)"
        return "t (s)"

    def setup(self, ax):
        if self.log:
            symlog_x(ax, self.linthresh, self.xlim[1])
        ax.set_xlim(*self.xlim)

    def stage_x(self, s):
        """The x range of a stage on the linear axis."""
        idx = s["idx"]
        if self.travel:
            if not idx.size:
                return None
            return float(self.raw[idx[0]]), float(self.raw[idx[-1]])
        if s["start"] is None or s["end"] is None:
            return None
        return s["start"], s["end"]


def symlog_x(ax, linthresh, xmax):
    """A symlog abscissa from 0: the linear part [0, linthresh] short, ticks at 0 and the
    decades (minor ticks 2..9 within each), none inside the linear part."""
    from matplotlib.ticker import FixedLocator, NullFormatter
    ax.set_xscale("symlog", linthresh=linthresh, linscale=0.25)
    if xmax <= linthresh:
        return
    k0, k1 = math.ceil(math.log10(linthresh) - 1e-9), math.floor(math.log10(xmax) + 1e-9)
    step = 1 if k1 - k0 <= 7 else 2
    ax.xaxis.set_major_locator(FixedLocator([0.0] + [10.0 ** k for k in range(k0, k1 + 1, step)]))
    minor = [m * 10.0 ** k for k in range(k0 - 1, k1 + 1) for m in range(2, 10)
             if linthresh <= m * 10.0 ** k <= xmax]
    ax.xaxis.set_minor_locator(FixedLocator(minor))
    ax.xaxis.set_minor_formatter(NullFormatter())


def stage_colours(n):
    if n <= 10:
        base = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        return [base[k % len(base)] for k in range(n)]
    cmap = matplotlib.colormaps["viridis"]
    return [cmap(0.9 * k / max(n - 1, 1)) for k in range(n)]


def drive_text(d, s):
    """'ω0 0.02 -> 0.04 rad/s' for the drives of a stage (start -> end when they differ)."""
    parts = []
    idx = s["idx"]
    if not idx.size:
        return ""
    for key, a in d["drives"].items():
        v0, v1 = a[idx[0]], a[idx[-1]]
        unit = d["units"].get(key, "")
        name = SHORT_DRIVE.get(key, key.split("_", 1)[-1])
        val = fmt(v0, 3) if np.isclose(v0, v1, rtol=1e-9, atol=0.0) else f"{fmt(v0, 3)}→{fmt(v1, 3)}"
        parts.append(f"{name} {val}{' ' + unit if unit else ''}")
    return ", ".join(parts)


def stage_label(d, s, long=True):
    k = s["index"]
    lab = f"{k}" + (f": {s['name']}" if s["name"] else "")
    if not long:
        return lab
    extra = []
    dt = drive_text(d, s)
    if dt:
        extra.append(dt)
    if s["end_reason"] == "steady":
        extra.append("steady" + (f" after {fmt(s['time_to_steady'], 3)} s"
                                 if s["time_to_steady"] is not None else ""))
    elif s["end_reason"] == "arrest":
        extra.append("arrested")
    if extra:
        lab += " (" + "; ".join(extra) + ")"
    return lab


def draw_stage_marks(ax, axis, d, top=False):
    """Linear abscissa: shade every other stage, a line at each stage start, names on top."""
    if axis.log or len(d["stages"]) < 2:
        return
    lo, hi = axis.xlim
    width = hi - lo
    for s in d["stages"]:
        xr = axis.stage_x(s)
        if xr is None:
            continue
        a, b = xr
        if s["index"] % 2 == 1:
            ax.axvspan(a, b, color="0.93", lw=0, zorder=0)
        if s["index"] > 0:
            ax.axvline(a, color="0.35", lw=0.8, ls=(0, (4, 2)), zorder=1)
        if top:
            long = (b - a) > 0.12 * width
            lab = stage_label(d, s, long=False) if long else str(s["index"])
            ax.annotate(lab, xy=(0.5 * (a + b), 1.0), xycoords=("data", "axes fraction"),
                        xytext=(0, 3), textcoords="offset points", ha="center", va="bottom",
                        fontsize=8, color="0.2", annotation_clip=False)


# ----------------------------------------------------------------------------------------------
# series.png


def spans_decades(vals, decades=1.3):
    v = vals[np.isfinite(vals)]
    return v.size > 1 and np.all(v > 0) and v.max() > 10 ** decades * v.min()


def tame(ax, vals, log):
    """Linear axes: no offset notation; a (numerically) constant series gets a sensible range."""
    if log:
        return
    ax.ticklabel_format(axis="y", useOffset=False)
    v = vals[np.isfinite(vals)]
    if not v.size:
        return
    lo, hi = float(v.min()), float(v.max())
    scale = max(abs(lo), abs(hi))
    if hi - lo <= 1e-6 * scale:
        pad = 0.05 * scale if scale > 0 else 1.0
        ax.set_ylim(lo - pad, hi + pad)


def panel_list(d, axis):
    """[(ylabel, [(values, label, linestyle)], log, kind)] for series.png."""
    panels = []
    for key, a in d["drives"].items():
        unit = d["units"].get(key, "")
        lab = DRIVE_LABELS.get(key, key.split("_", 1)[-1])
        panels.append((f"drive: {lab}" + (f"\n({unit})" if unit else ""), [(a, None, "-")],
                       False, "drive"))
    if d["travel"] is not None and not axis.travel:
        unit = d["travel_unit"] or ""
        travel, what = d["travel"], "wall travel"
        if axis.per_stage:          # the travel within each stage, as the abscissa is
            travel = travel.copy()
            for s in d["stages"]:
                if s["idx"].size:
                    travel[s["idx"]] -= d["travel"][s["idx"][0]]
            what = "wall travel\nsince stage start"
        panels.append((what + (f" ({unit})" if unit else ""), [(travel, None, "-")], False,
                       "travel"))
    used = set()
    spec = SCENE_PANELS.get(d["scene"], [])
    for title, items in spec:
        used.add(title)
        lines = []
        unit = ""
        for name, lab, sign, ls in items:
            if name not in d["scalars"]:
                continue
            used.add(name)
            lines.append((sign * d["scalars"][name], lab, ls))
            unit = unit or d["units"].get(name, "")
        if not lines:
            continue
        ylabel = LABELS.get(title, title.replace("_", " "))
        panels.append((ylabel + (f"\n({unit})" if unit and unit != "1" else ""), lines, None,
                       "scalar"))
    for name, a in d["scalars"].items():
        if name in used or name == "steady_measure":
            continue
        unit = d["units"].get(name, "")
        panels.append((LABELS.get(name, name.replace("_", " "))
                       + (f"\n({unit})" if unit and unit != "1" else ""), [(a, None, "-")], None,
                       "scalar"))
    if "steady_measure" in d["scalars"]:
        panels.append((r"steady measure" + "\n" + r"$\max|t_0\,\partial_t g|/g$",
                       [(d["scalars"]["steady_measure"], None, "-")], True, "steady"))
    return panels


def looks_for_steady(d):
    return d["mode"] == "transient-to-steady" or any(
        s["end_reason"] == "steady" or s["time_to_steady"] is not None for s in d["stages"])


def ss_tol(d):
    return finite(d["case"].get("solver", {}).get("ss_tol")) if d["case"] else None


def plot_lines(ax, axis, d, lines, log, colours):
    """Draw the lines of one panel; returns the values drawn (for the axis range)."""
    drawn = []
    multi_series = len(lines) > 1
    for gi, (s, idx, x) in enumerate(axis.groups):
        col = colours[s["index"]] if axis.per_stage else None
        for li, (vals, lab, ls) in enumerate(lines):
            y = vals[idx]
            if log:
                y = np.where(np.isfinite(y) & (y > 0), y, np.nan)
            c = col if col is not None else (f"C{li}" if multi_series else "C0")
            label = lab if (gi == 0 and lab) else None
            ax.plot(x, y, color=c, ls=ls, lw=1.5, marker="o", ms=2.2, label=label)
            stop = d["entry"][idx] == 3
            if np.any(stop):
                ax.plot(x[stop], y[stop], ls="none", marker="*", ms=9, color=c, mec="k",
                        mew=0.5, zorder=5, clip_on=False)
            drawn.append(y)
    return np.concatenate(drawn) if drawn else np.array([])


def title_of(d):
    bits = [d["scene"] if d["scene"] != d["name"] else "", d["mode"]]
    if d["state"]:
        bits.append(f"end state {d['state']}")
    title = f"{d['name']}: " + ", ".join(b for b in bits if b)
    t_end = float(np.max(d["t"]))
    title += f", t = 0 ... {fmt(t_end)} s"
    if len(d["stages"]) > 1:
        title += f", {len(d['stages'])} stages"
    return title


def stage_legend(fig_ax, d, colours):
    handles = [Line2D([], [], color=colours[s["index"]], lw=2, label=stage_label(d, s))
               for s in d["stages"] if s["idx"].size]
    ncol = 1 if len(handles) <= 3 else 2
    fig_ax.legend(handles=handles, loc="center", ncol=ncol, frameon=False, fontsize=8,
                  title="stages", title_fontsize=8)


def panel_figure(d, axis, n, panel_h, colours):
    """A column of n panels sharing the abscissa, under a legend of the stages (per-stage
    abscissa only) and above a row for notes: (fig, axes, notes axes)."""
    legend_rows = 0
    if axis.per_stage:
        nst = sum(1 for s in d["stages"] if s["idx"].size)
        legend_rows = nst if nst <= 3 else (nst + 1) // 2
    leg_h = 0.0 if not legend_rows else 0.35 + 0.17 * legend_rows
    note_h = 0.2
    fig = plt.figure(figsize=(9.0, 0.75 + panel_h * n + leg_h + note_h), constrained_layout=True)
    ratios = ([leg_h] if leg_h else []) + [panel_h] * n + [note_h]
    gs = fig.add_gridspec(len(ratios), 1, height_ratios=ratios)
    first = 0
    if leg_h:
        lax = fig.add_subplot(gs[0])
        lax.axis("off")
        stage_legend(lax, d, colours)
        first = 1
    axes = []
    for i in range(n):
        axes.append(fig.add_subplot(gs[first + i], sharex=axes[0] if axes else None))
    nax = fig.add_subplot(gs[first + n])
    nax.axis("off")
    return fig, axes, nax


def write_notes(nax, notes):
    if notes:
        nax.text(0.0, 0.0, "; ".join(notes), transform=nax.transAxes, fontsize=7, color="0.3",
                 ha="left", va="bottom")


def constant(vals):
    v = vals[np.isfinite(vals)]
    return v.size > 0 and float(v.max() - v.min()) <= 1e-6 * max(abs(float(v.max())),
                                                                 abs(float(v.min())), 1e-300)


def plot_series(d, axis, out, dpi):
    panels, notes = [], []
    for p in panel_list(d, axis):
        ylabel, lines, log, kind = p
        if kind == "scalar" and len(lines) == 1 and constant(lines[0][0]) and d["nt"] > 1:
            name = ylabel.split("\n")[0]
            unit = ylabel.split("\n")[1].strip("()") if "\n" in ylabel else ""
            v = float(lines[0][0][np.isfinite(lines[0][0])][0])
            notes.append(f"{name} = {fmt(v)}{' ' + unit if unit else ''} throughout")
            continue
        panels.append(p)
    if not panels:
        raise Fail(f"{d['path']}: /series holds no scalar series to plot")
    colours = stage_colours(len(d["stages"]))
    n = len(panels)
    fig, axes, nax = panel_figure(d, axis, n, PANEL_H, colours)
    for i, (ylabel, lines, log, kind) in enumerate(panels):
        ax = axes[i]
        if log is None:
            log = all(spans_decades(v) for v, _, _ in lines)
        axis.setup(ax)
        if log:
            ax.set_yscale("log")
        vals = plot_lines(ax, axis, d, lines, log, colours)
        tame(ax, vals, log)
        if kind == "steady" and looks_for_steady(d):
            tol = ss_tol(d)
            if tol is not None:
                ax.axhline(tol, color="k", ls=":", lw=1)
                ax.annotate(f"solver.ss_tol = {tol:g}", xy=(1.0, tol),
                            xycoords=("axes fraction", "data"), xytext=(-3, 3),
                            textcoords="offset points", ha="right", va="bottom", fontsize=7)
        draw_stage_marks(ax, axis, d, top=(i == 0))
        ax.set_ylabel(ylabel, fontsize=9)
        ax.grid(True, alpha=0.3, which="major")
        if any(lab for _, lab, _ in lines):
            if axis.per_stage:
                handles = [Line2D([], [], color="0.3", ls=ls, lw=1.5, label=lab)
                           for _, lab, ls in lines if lab]
                ax.legend(handles=handles, fontsize=7, loc="best")
            else:
                ax.legend(fontsize=7, loc="best")
        if i < n - 1:
            ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel(axis.label())
    if any(np.any(d["entry"][g[1]] == 3) for g in axis.groups):
        notes.append("★ early stop (steady state detected / arrest)")
    write_notes(nax, notes)
    title = title_of(d)
    fig.suptitle(title, fontsize=11, color="red" if d["state"] == "arrested" else "black")
    save(fig, out, dpi)


# ----------------------------------------------------------------------------------------------
# band.png (split-bottom)


def plot_band(d, axis, out, dpi):
    colours = stage_colours(len(d["stages"]))
    has_dome = "dome_height" in d
    n = 2 + (1 if has_dome else 0)
    fig, axes, nax = panel_figure(d, axis, n, 2.1, colours)
    rc = d.get("R_c", np.zeros(d["nt"]))
    de = d.get("delta", np.zeros(d["nt"]))
    fit = np.isfinite(rc) & np.isfinite(de) & (rc != 0) & (de != 0)
    r_lo = d["R_shaft"] if d["R_shaft"] is not None else 0.0
    r_hi = d["R_out"] if d["R_out"] is not None else (np.nanmax(rc[fit]) if fit.any() else 1.0)
    inside = fit & (rc >= r_lo) & (rc <= r_hi) & (de > 0)
    outside = fit & ~inside
    ax_r, ax_d = axes[0], axes[1]
    for ax in axes:
        axis.setup(ax)
    for gi, (s, idx, x) in enumerate(axis.groups):
        c = colours[s["index"]] if axis.per_stage else "C0"
        m = inside[idx]
        for ax, vals in ((ax_r, rc), (ax_d, de)):
            y = np.where(m, vals[idx] * MM, np.nan)
            ax.plot(x, y, color=c, lw=1.5, marker="o", ms=3)
        mo = outside[idx]
        if np.any(mo):
            below = rc[idx][mo] < r_lo
            ya = np.where(below, r_lo, r_hi) * MM
            for sel, mk in ((below, "v"), (~below, "^")):
                if np.any(sel):          # (an empty unclipped line upsets the layout)
                    ax_r.plot(x[mo][sel], ya[sel], ls="none", marker=mk, mfc="none", mec=c,
                              ms=6, clip_on=False)
        if has_dome:
            dome = d["dome_height"]
            cols = dome[:, None] if dome.ndim == 1 else dome
            lab = d.get("dome_labels")
            lab = np.atleast_1d(lab) if lab is not None else None
            for j in range(cols.shape[1]):
                y = cols[idx, j]
                y = np.where(np.isfinite(y) & (y > 0), y * MM, np.nan)
                name = None
                if gi == 0 and cols.shape[1] > 1:
                    name = (f"r = {fmt(float(lab[j]), 3)} $R_S$" if lab is not None
                            and j < lab.size else f"column {j}")
                axes[2].plot(x, y, color=c if cols.shape[1] == 1 or axis.per_stage else f"C{j}",
                             ls=["-", "--", ":", "-."][j % 4], lw=1.5, marker="o", ms=2.5,
                             label=name)
    ax_r.set_ylim(r_lo * MM - 0.5, r_hi * MM + 0.5)
    if d["R_S"] is not None:
        ax_r.axhline(d["R_S"] * MM, color="k", ls=":", lw=1)
        ax_r.annotate("$R_S$", xy=(1.0, d["R_S"] * MM), xycoords=("axes fraction", "data"),
                      xytext=(-3, 3), textcoords="offset points", ha="right", va="bottom",
                      fontsize=8)
    ax_r.axhspan(r_lo * MM - 0.5, r_lo * MM, color=SHAFT_COLOUR, alpha=0.5, lw=0)
    ax_r.annotate(r"$R_\mathrm{shaft}$", xy=(1.0, r_lo * MM), xycoords=("axes fraction", "data"),
                  xytext=(-3, 3), textcoords="offset points", ha="right", va="bottom", fontsize=8)
    if has_dome:
        dh = d["summary"].get("dome_height_m")
        if isinstance(dh, dict):
            for j, (k, v) in enumerate(sorted(dh.items())):
                v = finite(v)
                if v is not None:
                    axes[2].axhline(v * MM, color="0.5", lw=0.9, ls=["-", "--", ":", "-."][j % 4])
                    axes[2].annotate(f"final, {k.replace('r_', 'r = ')}", xy=(1.0, v * MM),
                                     xycoords=("axes fraction", "data"), xytext=(-3, 2),
                                     textcoords="offset points", ha="right", va="bottom",
                                     fontsize=7, color="0.35")
    bf = d["summary"].get("band_fit") if isinstance(d["summary"].get("band_fit"), dict) else {}
    rcs, des = finite(bf.get("R_c_m")), finite(bf.get("delta_m"))
    if rcs is not None and des is not None and bf.get("ok", True):
        for ax, v in ((ax_r, rcs), (ax_d, des)):
            ax.axhline(v * MM, color="C3", ls="--", lw=1, label="final state (summary.json)")
            ax.legend(fontsize=7, loc="best")
    ax_r.set_ylabel(r"band centre $R_c$ (mm)")
    ax_d.set_ylabel(r"band width $\delta$ (mm)")
    if has_dome:
        axes[2].set_ylabel("dome height (mm)")
        handles, labels = axes[2].get_legend_handles_labels()
        if handles:
            if axis.per_stage:      # the colours are the stages': the legend says the style
                handles = [Line2D([], [], color="0.3", ls=h.get_linestyle(), lw=1.5)
                           for h in handles]
            axes[2].legend(handles, labels, fontsize=7, loc="best")
    for i, ax in enumerate(axes):
        draw_stage_marks(ax, axis, d, top=(i == 0))
        ax.grid(True, alpha=0.3)
        if i < n - 1:
            ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel(axis.label())
    notes = []
    nofit = int(np.sum(~fit))
    if nofit:
        notes.append(f"{nofit} of {d['nt']} entries without a fit (skipped)")
    if outside.any():
        notes.append(f"{int(outside.sum())} fits with R_c outside [R_shaft, R_out] (open "
                     "triangles on the edge)")
    if not fit.any():
        ax_r.text(0.5, 0.5, "no band fit at any entry", transform=ax_r.transAxes, ha="center",
                  va="center", color="0.4")
    if notes:
        write_notes(nax, notes)
    h = d["H"]
    fig.suptitle(f"{d['name']}: shear band (erf fit of the mid-plane profile)"
                 + (f", H = {fmt(h * MM)} mm" if h else ""), fontsize=11)
    save(fig, out, dpi)


# ----------------------------------------------------------------------------------------------
# frames


def frame_indices(nt, every):
    idx = list(range(0, nt, every))
    if idx[-1] != nt - 1:
        idx.append(nt - 1)
    return idx


def normaliser(d, i):
    """(speed w is divided by at entry i, the scheduled drive's key or None, how it was chosen)."""
    for key in SPEED_DRIVES:
        if key in d["drives"]:
            v = d["drives"][key][i]
            if np.isfinite(v) and v != 0:
                return abs(v), key, "the scheduled drive"
            a = np.abs(d["drives"][key])
            a = a[np.isfinite(a)]
            if a.size and a.max() > 0:
                return float(a.max()), key, "drive at rest: its largest scheduled value"
    w = d["w_wall"]
    if w:
        return abs(w), None, ("the surface speed of the final state" if d["scene"] == "chute"
                              else "")
    return d.get("w_max") or 1.0, None, "w_wall is 0: the largest |w| of the frames"


def frame_title(d, i):
    k = int(d["stage"][i])
    s = d["stages"][k] if k < len(d["stages"]) else None
    kind = ENTRY_KINDS.get(int(d["entry"][i]), f"entry kind {int(d['entry'][i])}")
    if int(d["entry"][i]) == 3 and s and s["end_reason"] in ("steady", "arrest"):
        kind = "steady state detected" if s["end_reason"] == "steady" else "arrest detected"
    stage = ""
    if len(d["stages"]) > 1 or d["has_stages"]:
        stage = f"   stage {k}" + (f" ({s['name']})" if s and s["name"] else "")
    return f"{d['name']}:  t = {fmt(d['t'][i])} s{stage}   [{kind}, entry {i + 1}/{d['nt']}]"


class Strip:
    """The strip under a frame: the load (or max g) against time, the current entry marked."""

    def __init__(self, d):
        self.d = d
        name = LOAD_SERIES.get(d["scene"])
        if name not in d["scalars"]:
            name = "max_g" if "max_g" in d["scalars"] else next(iter(d["scalars"]), None)
        self.name = name
        self.y = d["scalars"][name] if name else None
        t = d["t"]
        pos = t[t > 0]
        self.log_t = (len(d["stages"]) == 1 and pos.size > 1 and pos.max() > 100 * pos.min())
        self.linthresh = float(pos.min()) if pos.size else 1.0
        self.log_y = self.y is not None and spans_decades(self.y)

    def setup(self, ax):
        d = self.d
        self.ax = ax
        if self.y is None:
            ax.axis("off")
            return
        t = d["t"]
        if self.log_t:
            symlog_x(ax, self.linthresh, float(t.max()))
        if self.log_y:
            ax.set_yscale("log")
        y = np.where(np.isfinite(self.y) & (self.y > 0), self.y, np.nan) if self.log_y else self.y
        self.yp = y
        ax.plot(t, y, color="0.45", lw=1.0)
        if len(d["stages"]) > 1:
            for s in d["stages"][1:]:
                if s["start"] is not None:
                    ax.axvline(s["start"], color="0.35", lw=0.7, ls=(0, (4, 2)))
        self.vline = ax.axvline(t[0], color="C3", lw=0.8)
        (self.dot,) = ax.plot([t[0]], [y[0]], marker="o", ms=6, color="C3", zorder=5)
        ax.set_xlim(float(t.min()), float(t.max()) if t.max() > t.min() else float(t.min()) + 1)
        lab = LABELS.get(self.name, self.name.replace("_", " "))
        unit = d["units"].get(self.name, "")
        ax.set_ylabel(lab.split(" $")[0] + (f"\n({unit})" if unit and unit != "1" else ""),
                      fontsize=7)
        ax.set_xlabel("t (s)", fontsize=8, labelpad=1)
        ax.tick_params(labelsize=7)
        if not self.log_y:
            ax.ticklabel_format(axis="y", useOffset=False)
        ax.grid(True, alpha=0.3)

    def update(self, i):
        if self.y is None:
            return
        t = self.d["t"][i]
        self.vline.set_xdata([t, t])
        self.dot.set_data([t], [self.yp[i]])


def frame_texts(fig):
    return (fig.text(0.5, 0.975, "", ha="center", va="top", fontsize=9.5),
            fig.text(0.5, 0.925, "", ha="center", va="top", fontsize=8.5, color="0.25"))


class Frames2D:
    """omega/omega0 maps; the axes are built once (setup), each frame only updates them."""

    def __init__(self, d, indices):
        self.d = d
        self.strip = Strip(d)
        W, H = FRAME_SIZE
        rmax = d["rf"][-1] * MM
        top = d["zf"][-1] * MM
        ytop = top * 1.04 if d["top"] == "plate" else top
        self.ytop = ytop
        self.rmax = rmax
        # the map's box in inches, aspect equal, then the colour bar right beside it
        avail_w, avail_h = W - 1.9, H - 2.1
        h = avail_h
        w = h * rmax / ytop
        if w > avail_w:
            w = avail_w
            h = w * ytop / rmax
        left = 0.75 + 0.5 * (avail_w - w)
        bottom = 1.45 + 0.5 * (avail_h - h)
        self.map_rect = (left / W, bottom / H, w / W, h / H)
        self.cb_rect = ((left + w + 0.15) / W, bottom / H, 0.14 / W, h / H)
        self.strip_rect = (0.75 / W, 0.42 / H, (W - 1.9) / W, 0.62 / H)
        self.cs = None

    def setup(self, fig):
        d = self.d
        ax = self.ax = fig.add_axes(self.map_rect)
        cmap = matplotlib.colormaps[CMAP].with_extremes(bad="#9a9a9a")
        nz, nr = d["zc"].size, d["rc"].size
        self.mesh = ax.pcolormesh(d["rf"] * MM, d["zf"] * MM, np.zeros((nz, nr)), cmap=cmap,
                                  vmin=0.0, vmax=1.0, shading="flat", rasterized=True)
        r_shaft = (d["R_shaft"] if d["R_shaft"] is not None else d["rf"][0]) * MM
        ax.add_patch(Rectangle((0.0, 0.0), r_shaft, self.ytop, facecolor=SHAFT_COLOUR,
                               edgecolor=SHAFT_EDGE, lw=0.8, zorder=3))
        top = d["zf"][-1] * MM
        if d["top"] == "plate":
            ax.add_patch(Rectangle((r_shaft, top), self.rmax - r_shaft, 0.04 * top,
                                   facecolor=PLATE_COLOUR, edgecolor="none", zorder=3))
        if d["R_S"] is not None:
            ax.plot([d["R_S"] * MM], [0.0], marker="^", ms=7, color="k", mec="white", mew=0.6,
                    clip_on=False, zorder=6)
        ax.set_xlim(0.0, self.rmax)
        ax.set_ylim(0.0, self.ytop)
        ax.set_xlabel("r (mm)", fontsize=8, labelpad=1)
        ax.set_ylabel("z (mm)", fontsize=8)
        ax.tick_params(labelsize=7)
        cb = fig.colorbar(self.mesh, cax=fig.add_axes(self.cb_rect),
                          ticks=[0.0, 0.25, 0.5, 0.75, 1.0])
        cb.ax.tick_params(labelsize=7)
        cb.set_label(r"$\omega/\omega_0$", fontsize=8)
        self.title, self.sub = frame_texts(fig)
        self.strip.setup(fig.add_axes(self.strip_rect))

    def update(self, i):
        d = self.d
        norm, key, how = normaliser(d, i)
        W = np.ma.masked_invalid(np.asarray(d["snap_w"][i], dtype=float) / norm)
        self.mesh.set_array(W)
        if self.cs is not None:
            for c in self.cs.collections:
                c.remove()
            self.cs = None
        if W.count():
            lo, hi = float(W.min()), float(W.max())
            levels = [v for v in LEVELS if lo < v < hi]
            if levels:
                self.cs = self.ax.contour(d["rc"] * MM, d["zc"] * MM, W, levels=levels,
                                          colors="k", linewidths=0.6)
        self.title.set_text(frame_title(d, i))
        self.sub.set_text(rf"$\omega/\omega_0$, $\omega_0$ = {fmt(norm, 4)} "
                          f"{d['w_unit'] or 'rad/s'}" + (f" ({how})" if how else "")
                          + "; contours 0.1, 0.3, 0.5, 0.7, 0.9")
        self.strip.update(i)


class Frames1D:
    """w/w_wall and g profiles; fixed axes over all frames."""

    def __init__(self, d, indices):
        self.d = d
        self.strip = Strip(d)
        self.x = d["xc"] * MM
        lo, hi, glo, ghi = 0.0, 1.0, np.inf, -np.inf
        for i in indices:
            norm, _, _ = normaliser(d, i)
            w = np.asarray(d["snap_w"][i], dtype=float) / norm
            g = np.asarray(d["snap_g"][i], dtype=float)
            w = w[np.isfinite(w)]
            g = g[np.isfinite(g) & (g > 0)]
            if w.size:
                lo, hi = min(lo, float(w.min())), max(hi, float(w.max()))
            if g.size:
                glo, ghi = min(glo, float(g.min())), max(ghi, float(g.max()))
        pad = 0.04 * (hi - lo)
        self.wlim = (lo - pad, hi + pad)
        if not np.isfinite(glo):
            glo, ghi = 1e-6, 1.0
        if ghi <= glo * 1.0001:
            glo, ghi = glo / 2, ghi * 2
        self.glim = (glo / 1.5, ghi * 1.5)
        W, H = FRAME_SIZE
        self.rects = ((0.75 / W, 1.45 / H, 2.95 / W, 2.35 / H),
                      (4.65 / W, 1.45 / H, 2.95 / W, 2.35 / H),
                      (0.75 / W, 0.42 / H, 6.85 / W, 0.62 / H))
        self.sym = {"drive_wall_speed": r"$v_\mathrm{wall}$", "drive_inner_speed": r"$\Omega_i$"}
        self.ref = self.sym.get(next((k for k in SPEED_DRIVES if k in d["drives"]), None),
                                r"$w_\mathrm{wall}$")

    def setup(self, fig):
        d = self.d
        ax_w = fig.add_axes(self.rects[0])
        ax_g = fig.add_axes(self.rects[1])
        if d["final_w_norm"] is not None and d["final_w_norm"].shape == self.x.shape:
            ax_w.plot(self.x, d["final_w_norm"], color="0.6", ls="--", lw=1.0,
                      label="final state")
        if d["final_g"] is not None and d["final_g"].shape == self.x.shape:
            gf = np.where(d["final_g"] > 0, d["final_g"], np.nan)
            ax_g.plot(self.x, gf, color="0.6", ls="--", lw=1.0, label="final state")
        (self.lw,) = ax_w.plot(self.x, np.full_like(self.x, np.nan), color="C0", lw=1.8,
                               label="at t")
        (self.lg,) = ax_g.plot(self.x, np.full_like(self.x, np.nan), color="C1", lw=1.8,
                               label="at t")
        ax_g.set_yscale("log")
        ax_w.set_ylim(*self.wlim)
        ax_g.set_ylim(*self.glim)
        coord = d["coordinate"] or "x"
        wn = {"v_x": "$v_x$", "omega": r"$\omega$"}.get(d["w_name"], d["w_name"] or "w")
        ax_w.set_ylabel(f"{wn} / {self.ref}", fontsize=8)
        ax_g.set_ylabel("fluidity g (1/s)", fontsize=8)
        for ax in (ax_w, ax_g):
            ax.set_xlim(d["xf"][0] * MM, d["xf"][-1] * MM)
            ax.set_xlabel(f"{coord} (mm)", fontsize=8, labelpad=1)
            ax.tick_params(labelsize=7)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7, loc="best")
        self.title, self.sub = frame_texts(fig)
        self.strip.setup(fig.add_axes(self.rects[2]))

    def update(self, i):
        d = self.d
        norm, key, how = normaliser(d, i)
        self.lw.set_ydata(np.asarray(d["snap_w"][i], dtype=float) / norm)
        g = np.asarray(d["snap_g"][i], dtype=float)
        self.lg.set_ydata(np.where(np.isfinite(g) & (g > 0), g, np.nan))
        self.title.set_text(frame_title(d, i))
        ref = self.sym.get(key, r"$w_\mathrm{wall}$")
        self.sub.set_text(f"{ref} = {fmt(norm, 4)} {d['w_unit']}" + (f"  ({how})" if how else ""))
        self.strip.update(i)


def write_frames(d, outdir, every, want_png, want_gif, fps, dpi):
    """PNG frames and / or the GIF in one pass: each frame is drawn once, then saved as PNG and
    grabbed by the PillowWriter."""
    from matplotlib.animation import PillowWriter
    indices = frame_indices(d["nt"], every)
    if not d["w_wall"]:
        d["w_max"] = max(float(np.nanmax(np.abs(d["snap_w"][i]))) for i in indices) or 1.0
    painter = (Frames2D if d["two_d"] else Frames1D)(d, indices)
    fig = plt.figure(figsize=FRAME_SIZE, dpi=dpi)
    written = []
    fdir = os.path.join(outdir, "frames")
    gif = os.path.join(outdir, "frames.gif")
    try:
        if want_png:
            try:
                os.makedirs(fdir, exist_ok=True)
                for old in glob.glob(os.path.join(fdir, "frame_*.png")):
                    os.remove(old)           # stale frames of an earlier call
            except OSError as e:
                raise Fail(f"{fdir}: cannot write ({e.strerror or e})")
        painter.setup(fig)
        writer = PillowWriter(fps=fps) if want_gif else None
        if writer is not None:
            writer.setup(fig, gif, dpi=dpi)
        for n, i in enumerate(indices):
            painter.update(i)
            if want_png:
                p = os.path.join(fdir, f"frame_{n:04d}.png")
                try:
                    fig.savefig(p, dpi=dpi)
                except OSError as e:
                    raise Fail(f"{p}: cannot write ({e.strerror or e})")
            if writer is not None:
                writer.grab_frame()
        if writer is not None:
            try:
                writer.finish()
            except OSError as e:
                raise Fail(f"{gif}: cannot write ({e.strerror or e})")
        if want_png:
            written.append(os.path.join(fdir, f"frame_0000.png ... frame_{len(indices) - 1:04d}.png"))
        if want_gif:
            written.append(gif)
    finally:
        plt.close(fig)
    return written, len(indices)


# ----------------------------------------------------------------------------------------------


def save(fig, out, dpi):
    try:
        fig.savefig(out, dpi=dpi)
    except OSError as e:
        raise Fail(f"{out}: cannot write ({e.strerror or e})")
    finally:
        plt.close(fig)


def default_out(rdir):
    return rdir.rstrip(os.sep) + "-plots"


def parser():
    p = argparse.ArgumentParser(prog="plot_series.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("result", metavar="RESULT", help="result directory or its <case>.h5")
    p.add_argument("--out", metavar="DIR", help="output directory (default RESULT-plots)")
    p.add_argument("--x", choices=("time", "travel"), default="time",
                   help="abscissa: time (default) or the accumulated wall travel")
    p.add_argument("--log-time", action="store_true",
                   help="one curve per stage against the time since its start, log axis")
    p.add_argument("--frames", action="store_true", help="PNG frames of the snapshots")
    p.add_argument("--gif", action="store_true", help="an animated GIF of the snapshots")
    p.add_argument("--every", type=int, default=1, metavar="K",
                   help="every K-th snapshot (and the last) for --frames / --gif (default 1)")
    p.add_argument("--fps", type=float, default=5.0, help="GIF frames per second (default 5)")
    p.add_argument("--dpi", type=int, default=100, help="image resolution (default 100)")
    return p


def run(args):
    if args.every < 1:
        raise Fail(f"--every {args.every}: must be at least 1")
    if args.fps <= 0:
        raise Fail(f"--fps {args.fps}: must be positive")
    want_snap = args.frames or args.gif
    d = load(args.result, want_snap)
    try:
        use_matplotlib()
        out = args.out or default_out(d["rdir"])
        if os.path.abspath(out).startswith(d["rdir"] + os.sep) or os.path.abspath(out) == d["rdir"]:
            warn(f"{out} is inside the result directory: the next `ngf run` into "
                 f"{d['rdir']} refuses it until these files are removed")
        try:
            os.makedirs(out, exist_ok=True)
        except OSError as e:
            raise Fail(f"{out}: cannot create ({e.strerror or e})")
        axis = Axis(d, args.x == "travel", args.log_time)
        written = []
        p = os.path.join(out, "series.png")
        plot_series(d, axis, p, args.dpi)
        written.append(p)
        if d["scene"] == "split_bottom":
            p = os.path.join(out, "band.png")
            if "R_c" in d or "delta" in d or "dome_height" in d:
                plot_band(d, axis, p, args.dpi)
                written.append(p)
            else:
                warn(f"{d['path']}: no /series/R_c, delta, dome_height; no band.png")
        if want_snap:
            w, _ = write_frames(d, out, args.every, args.frames, args.gif, args.fps, args.dpi)
            written += w
    finally:
        if "_file" in d:
            d["_file"].close()
    return written


def main(argv=None):
    args = parser().parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            written = run(args)
    except Fail as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 2
    except Exception as e:  # no tracebacks for the user; say what broke
        print(f"{PROG}: error: {type(e).__name__}: {e}", file=sys.stderr)
        return 2
    for p in written:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
