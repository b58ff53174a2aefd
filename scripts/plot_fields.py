#!/usr/bin/python3
"""Plot the 2D fields of ngf split-bottom shear cell (SBSC) results (see docs/output.md,
"HDF5 schema (2D scenes)") in the style of the paper's figures.

Usage:
  scripts/plot_fields.py map RESULT.h5 [-o OUT.png] [--title TEXT] [--no-clabel]
      omega/omega0 (/fields/w_norm) over (r, z) in mm: blue = still (0), white = the shear
      band (0.5), red = rotating (1), fixed range [0, 1]; contours at 0.1, 0.3, 0.5, 0.7, 0.9;
      the shaft as a blue-grey rectangle left of r = R_shaft; R_S marked on the bottom; a top
      plate (top = "plate") as a dark bar above z = H; non-finite cells grey.
      Default OUT: RESULT_map.png.

  scripts/plot_fields.py row A.h5 B.h5 ... [-o OUT.png] [--labels L1 L2 ...] [--title TEXT]
      a row of such maps (e.g. a fill-height or a pressure series) at one length scale and one
      colour scale, each titled by H (mm) and P_top (Pa), or by --labels (one per file, given
      after the files).  Default OUT: <first>_row.png.

  scripts/plot_fields.py profiles RESULT.h5 [MORE.h5 ...] [-o OUT.png] [--labels ...]
                         [--no-fit] [--title TEXT]
      (a) the mid-plane (z = H/2) radial profile of omega/omega0, interpolated linearly between
      the two nearest rows of cell centres, with the erf fit
      (A0/2) [erf((R_c - r)/delta) + 1] drawn dashed when a summary.json beside the .h5 has
      band_fit.{R_c_m, delta_m, A0}; (b) the vertical profile at r = 0.8 R_S, interpolated
      between the two nearest columns.  Several files overlay, with a legend.
      Default OUT: <first>_profiles.png.

  scripts/plot_fields.py bands INPUT [INPUT ...] [-o OUT.png] [--labels ...] [--title TEXT]
      the shear band over a fill-height series, log-log: (a) (R_S - R_c)/R_S against H/R_S with
      the literature line 0.5 (H/R_S)^(5/2); (b) delta against H (mm) with 1.4 H^(2/3).
      Each INPUT is either
        - a run's summary.json (or its directory): keys H_m, R_S_m (m) and
          band_fit: {R_c_m, delta_m, A0, rms, ill_conditioned}; all such runs form one series;
        - a series table series.csv (or a directory holding one): one series per table, one row
          per run, columns H, R_c, delta, R_S in metres (also accepted: H_m ... in metres,
          H_mm ... in millimetres), optional ill_conditioned (1/0, true/false) and label.
      Fits flagged ill_conditioned are drawn as open markers and listed in a footnote, as are
      points that cannot appear on log axes (R_c >= R_S, delta <= 0) and runs without a fit.
      --labels names the series (one per series, in order).  Default OUT: bands.png in the
      deepest directory common to the inputs.

Exit status: 0 on success, 1 on a bad or missing input (one line on stderr), 2 on bad usage.
The script runs with Debian's /usr/bin/python3 (numpy, matplotlib, h5py).
"""
import argparse
import csv
import json
import math
import os
import sys
import warnings

import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
from matplotlib.ticker import LogFormatter  # noqa: E402
import h5py  # noqa: E402

PROG = "plot_fields"
MM = 1e3                                  # m -> mm
LEVELS = (0.1, 0.3, 0.5, 0.7, 0.9)        # contour levels of omega/omega0
CMAP = "RdBu_r"                           # 0 blue (still) -> 0.5 white (band) -> 1 red (rotating)
SHAFT_COLOUR = "#7d8fab"                  # blue-grey
SHAFT_EDGE = "#3e4a5c"
PLATE_COLOUR = "#4d4d4d"
R_VERTICAL = 0.8                          # vertical profile at r = 0.8 R_S (paper, Fig. NGF b)
ERF = np.vectorize(math.erf, otypes=[float])


class Fail(Exception):
    """A user-facing error: one line on stderr, exit status 1."""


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
    """x as a float if it is a finite number, else None (JSON null, NaN, strings ...)."""
    if isinstance(x, bool) or x is None:
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def truthy(x):
    if isinstance(x, str):
        return x.strip().lower() in ("1", "true", "yes", "y", "t")
    return bool(x)


# ----------------------------------------------------------------------------------------------
# 2D result files


def load2d(path):
    """Everything the plots need from one 2D result file, as a dict (lengths in m)."""
    if not os.path.exists(path):
        raise Fail(f"{path}: no such file")
    if not os.path.isfile(path):
        raise Fail(f"{path}: is a directory, not a result file")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise Fail(f"{path}: not an HDF5 file")
    with f:
        if "grid/z_centres" not in f:
            hint = " (a 1D result: plot it with scripts/plot_profiles.py)" if "grid/centres" in f else ""
            raise Fail(f"{path}: not a 2D ngf result (no /grid/z_centres){hint}")
        for p in ("grid/r_centres", "grid/r_faces", "grid/z_faces", "fields/w_norm"):
            if p not in f:
                raise Fail(f"{path}: not a complete 2D ngf result (no /{p})")
        d = {"path": path, "stem": os.path.splitext(os.path.basename(path))[0],
             "dirname": os.path.basename(os.path.dirname(os.path.abspath(path)))}
        for key, p in (("rc", "grid/r_centres"), ("zc", "grid/z_centres"),
                       ("rf", "grid/r_faces"), ("zf", "grid/z_faces")):
            d[key] = np.asarray(f[p][()], dtype=float).ravel()
        w = np.asarray(f["fields/w_norm"][()], dtype=float)
        nr, nz = d["rc"].size, d["zc"].size
        if nr < 2 or nz < 2:
            raise Fail(f"{path}: grid too small ({nz} x {nr} cells)")
        if d["rf"].size != nr + 1 or d["zf"].size != nz + 1:
            raise Fail(f"{path}: /grid faces ({d['zf'].size}, {d['rf'].size}) do not match "
                       f"the centres ({nz}, {nr}) + 1")
        if w.shape != (nz, nr):
            raise Fail(f"{path}: /fields/w_norm has shape {w.shape}, expected (nz, nr) = ({nz}, {nr})")
        for key in ("rc", "zc", "rf", "zf"):
            if not np.all(np.isfinite(d[key])) or np.any(np.diff(d[key]) <= 0):
                raise Fail(f"{path}: /grid/{key[0]}_{'centres' if key[1] == 'c' else 'faces'} "
                           "is not strictly increasing")
        d["w"] = w
        d["R_S"] = finite(attr(f, "R_S"))
        if d["R_S"] is None or d["R_S"] <= 0:
            raise Fail(f"{path}: root attribute R_S (split radius, m) missing or not positive")
        r_shaft = finite(attr(f, "R_shaft"))
        d["R_shaft"] = r_shaft if r_shaft is not None else d["rf"][0]
        r_out = finite(attr(f, "R_out"))
        d["R_out"] = r_out if r_out is not None else d["rf"][-1]
        h = finite(attr(f, "H"))
        d["H"] = h if h is not None else d["zf"][-1]
        p_top = finite(attr(f, "P_top"))
        d["P_top"] = p_top if p_top is not None else 0.0
        d["top"] = str(attr(f, "top", "") or "")
        d["scene"] = str(attr(f, "scene", "") or "")
        d["state"] = str(attr(f, "state", "") or "")
        d["converged"] = attr(f, "converged", 1)
    return d


def problems(d):
    """Warnings for a run that is not a converged steady state."""
    out = []
    if d["converged"] == 0:
        out.append("NOT CONVERGED")
    if d["state"] == "arrested":
        out.append("ARRESTED")
    elif d["state"] == "transient":
        out.append("transient end state")
    return out


def hp_text(d, sep=", "):
    """'H = 20 mm, P = 19.5 Pa' (P_top given also when 0)."""
    return f"H = {d['H'] * MM:.4g} mm{sep}P = {d['P_top']:.4g} Pa"


def run_labels(runs, user):
    """Legend / title labels: --labels, else H and P_top (prefixed by the run directory when
    two runs would read the same)."""
    if user is not None:
        if len(user) != len(runs):
            raise Fail(f"--labels: {len(user)} label(s) for {len(runs)} file(s)")
        return list(user)
    labels = [hp_text(d) for d in runs]
    if len(set(labels)) < len(labels):
        same_stem = len({d["stem"] for d in runs}) == 1
        labels = [f"{d['dirname'] if same_stem else d['stem']}: {lab}" for d, lab in zip(runs, labels)]
    return labels


def y_top(d):
    """Upper edge of a map: the top of the layer, plus the plate bar under a plate."""
    top = d["zf"][-1] * MM
    return top * 1.04 if d["top"] == "plate" else top


def draw_map(ax, d, xmax, clabel=True):
    """One omega/omega0 map on ax; returns (mesh, contour set or None)."""
    W = np.ma.masked_invalid(d["w"])
    cmap = matplotlib.colormaps[CMAP].with_extremes(bad="#9a9a9a")  # NaN cells grey, not "band" white
    mesh = ax.pcolormesh(d["rf"] * MM, d["zf"] * MM, W, cmap=cmap, vmin=0.0, vmax=1.0,
                         shading="flat", rasterized=True)
    cs = None
    if W.count():
        lo, hi = float(W.min()), float(W.max())
        levels = [v for v in LEVELS if lo < v < hi]
        if levels:
            cs = ax.contour(d["rc"] * MM, d["zc"] * MM, W, levels=levels, colors="k",
                            linewidths=0.7)
            if clabel:
                ax.clabel(cs, fmt="%.1f", fontsize=7, inline=True)
    top = d["zf"][-1] * MM
    r_shaft = d["R_shaft"] * MM
    ax.add_patch(Rectangle((0.0, 0.0), r_shaft, y_top(d), facecolor=SHAFT_COLOUR, edgecolor=SHAFT_EDGE,
                           lw=0.8, zorder=3))
    if d["top"] == "plate":
        ax.add_patch(Rectangle((r_shaft, top), d["rf"][-1] * MM - r_shaft, 0.04 * top,
                               facecolor=PLATE_COLOUR, edgecolor="none", zorder=3))
    r_s = d["R_S"] * MM
    ax.plot([r_s], [0.0], marker="^", ms=8, color="k", mec="white", mew=0.6, clip_on=False,
            zorder=6)
    ax.annotate("$R_S$", xy=(r_s, 0.0), xytext=(0, 7), textcoords="offset points", ha="center",
                va="bottom", fontsize=8, zorder=6,
                bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.75))
    ax.set_xlim(0.0, xmax)
    ax.set_ylim(0.0, y_top(d))
    ax.set_aspect("equal", adjustable="box")
    ax.set_anchor("S")
    return mesh, cs


def colour_bar(fig, mesh, cs, axes, **kw):
    cb = fig.colorbar(mesh, ax=axes, ticks=[0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0], **kw)
    cb.set_label(r"$\omega/\omega_0$")
    if cs is not None:
        cb.add_lines(cs)
    cb.ax.text(0.5, -0.02, "still", transform=cb.ax.transAxes, ha="center", va="top", fontsize=8)
    cb.ax.text(0.5, 1.02, "rotating", transform=cb.ax.transAxes, ha="center", va="bottom",
               fontsize=8)
    return cb


def cmd_map(args):
    d = load2d(args.file)
    out = args.output or os.path.splitext(args.file)[0] + "_map.png"
    xmax = d["rf"][-1] * MM
    aspect = y_top(d) / xmax
    width = 7.5
    fig, ax = plt.subplots(figsize=(width, max(2.6, 0.78 * width * aspect + 1.3)),
                           constrained_layout=True)
    mesh, cs = draw_map(ax, d, xmax, clabel=not args.no_clabel)
    colour_bar(fig, mesh, cs, ax, shrink=0.9, pad=0.02)
    ax.set_xlabel("r (mm)")
    ax.set_ylabel("z (mm)")
    title = args.title or f"{d['stem']}: {hp_text(d)}" + (f", top {d['top']}" if d["top"] else "")
    warn_ = problems(d)
    if warn_:
        title += "\nWARNING: " + ", ".join(warn_)
    ax.set_title(title, fontsize=11, color="red" if warn_ else "black")
    save(fig, out, args.dpi)
    return out


def cmd_row(args):
    runs = [load2d(p) for p in args.files]
    labels = run_labels(runs, args.labels)
    out = args.output or os.path.splitext(args.files[0])[0] + "_row.png"
    n = len(runs)
    xmax = max(d["rf"][-1] for d in runs) * MM
    # explicit layout (inches): one length scale for every panel, bottoms (z = 0) aligned
    wp = 2.3 if n > 5 else 2.6 if n > 3 else 3.2
    scale = wp / xmax
    heights = [y_top(d) * scale for d in runs]
    hmax = max(heights)
    titles = []
    for d, lab in zip(runs, labels):
        w_ = problems(d)
        titles.append(((hp_text(d, sep="\n") if args.labels is None else lab)
                       + ("\n" + ", ".join(w_) if w_ else ""), bool(w_)))
    lines = max(t.count("\n") + 1 for t, _ in titles)
    left, gap, bottom, cb_gap, cb_w, right = 0.65, 0.5, 0.6, 0.25, 0.18, 0.85
    top = 0.2 * lines + 0.25 + (0.4 if args.title else 0.0)
    fw = left + n * wp + (n - 1) * gap + cb_gap + cb_w + right
    hcb = max(hmax, 1.1)
    fh = bottom + hcb + top
    fig = plt.figure(figsize=(fw, fh))
    mesh = cs = None
    axes = []
    for i, (d, h, (title, bad)) in enumerate(zip(runs, heights, titles)):
        ax = fig.add_axes(((left + i * (wp + gap)) / fw, bottom / fh, wp / fw, h / fh))
        axes.append(ax)
        mesh, cs_i = draw_map(ax, d, xmax, clabel=False)
        cs = cs_i if cs_i is not None else cs
        ax.set_xlabel("r (mm)")
        if i == 0:
            ax.set_ylabel("z (mm)")
        ax.set_title(title, fontsize=9, color="red" if bad else "black")
    cax = fig.add_axes(((left + n * wp + (n - 1) * gap + cb_gap) / fw, bottom / fh, cb_w / fw,
                        hcb / fh))
    cb = colour_bar(fig, mesh, cs, None, cax=cax)
    cb.ax.tick_params(labelsize=8)
    if args.title:
        fig.suptitle(args.title, y=1.0 - 0.12 / fh, va="top")
    save(fig, out, args.dpi)
    return out


def interp_axis(x, W, x0, axis):
    """W (nz, nr) linearly interpolated at x0 along axis (0: z rows, 1: r columns), between the two
    nearest centres; x0 outside the centres takes the nearest row/column."""
    k = int(np.clip(np.searchsorted(x, x0) - 1, 0, x.size - 2))
    t = float(np.clip((x0 - x[k]) / (x[k + 1] - x[k]), 0.0, 1.0))
    a, b = (W[k], W[k + 1]) if axis == 0 else (W[:, k], W[:, k + 1])
    return (1.0 - t) * a + t * b


def read_fit(h5path, d):
    """The erf band fit from the summary.json beside h5path, or None (with a warning when the
    summary is there but unusable)."""
    sp = os.path.join(os.path.dirname(os.path.abspath(h5path)), "summary.json")
    if not os.path.isfile(sp):
        return None
    try:
        with open(sp) as fh:
            s = json.load(fh)
    except (OSError, ValueError) as e:
        warn(f"{sp}: unreadable ({e}); no erf fit drawn")
        return None
    bf = s.get("band_fit") if isinstance(s, dict) else None
    if not isinstance(bf, dict):
        return None
    h_m = finite(s.get("H_m"))
    if h_m is not None and abs(h_m - d["H"]) > 1e-6 * max(h_m, d["H"]):
        warn(f"{sp}: H_m = {h_m:g} m does not match H = {d['H']:g} m of {h5path}; no erf fit drawn")
        return None
    fit = {k: finite(bf.get(k)) for k in ("R_c_m", "delta_m", "A0", "rms")}
    if fit["R_c_m"] is None or fit["delta_m"] is None or fit["A0"] is None or fit["delta_m"] <= 0:
        warn(f"{sp}: band_fit has no finite R_c_m, delta_m > 0, A0; no erf fit drawn")
        return None
    fit["ill"] = truthy(bf.get("ill_conditioned", False))
    return fit


def cmd_profiles(args):
    runs = [load2d(p) for p in args.files]
    labels = run_labels(runs, args.labels)
    out = args.output or os.path.splitext(args.files[0])[0] + "_profiles.png"
    fig, (ax_r, ax_z) = plt.subplots(1, 2, figsize=(12.5, 5.4 + 0.18 * len(runs)),
                                     constrained_layout=True,
                                     gridspec_kw={"width_ratios": [1.7, 1.0]})
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    any_fit = False
    for i, (d, lab) in enumerate(zip(runs, labels)):
        c = colours[i % len(colours)]
        w_ = problems(d)
        if w_:
            lab += " [" + ", ".join(w_) + "]"
        # (a) mid-plane
        w_mid = interp_axis(d["zc"], d["w"], 0.5 * d["H"], axis=0)
        ax_r.plot(d["rc"] * MM, w_mid, color=c, lw=2.2, alpha=0.5, marker="o", ms=2.5, label=lab)
        fit = None if args.no_fit else read_fit(d["path"], d)
        if fit is not None:
            any_fit = True
            r = np.linspace(d["rf"][0], d["rf"][-1], 400)
            v = 0.5 * fit["A0"] * (ERF((fit["R_c_m"] - r) / fit["delta_m"]) + 1.0)
            flab = (f"erf fit: $R_c$ = {fit['R_c_m'] * MM:.1f} mm, "
                    f"$\\delta$ = {fit['delta_m'] * MM:.1f} mm, $A_0$ = {fit['A0']:.2f}")
            if fit["ill"]:
                flab += " (ill-conditioned)"
            ax_r.plot(r * MM, v, color=c, lw=1.4, ls="--" if not fit["ill"] else ":", label=flab)
        # (b) vertical at 0.8 R_S
        r0 = R_VERTICAL * d["R_S"]
        if not d["rc"][0] <= r0 <= d["rc"][-1]:
            raise Fail(f"{d['path']}: r = {R_VERTICAL} R_S = {r0 * MM:g} mm is outside the cell "
                       f"centres [{d['rc'][0] * MM:g}, {d['rc'][-1] * MM:g}] mm")
        w_col = interp_axis(d["rc"], d["w"], r0, axis=1)
        ax_z.plot(w_col, d["zc"] * MM, color=c, lw=2, label=lab)
    r_ss = sorted({round(d["R_S"] * MM, 9) for d in runs})
    for r_s in r_ss:
        ax_r.axvline(r_s, color="0.4", ls=":", lw=1)
        ax_r.annotate("$R_S$", xy=(r_s, 1.0), xycoords=("data", "axes fraction"), xytext=(3, -3),
                      textcoords="offset points", ha="left", va="top", fontsize=9, color="0.3")
    r_shaft = max(d["R_shaft"] for d in runs) * MM
    ax_r.axvspan(0.0, r_shaft, color=SHAFT_COLOUR, alpha=0.35, lw=0)
    ax_r.set_xlim(0.0, max(d["rf"][-1] for d in runs) * MM)
    ax_r.set_ylim(-0.03, 1.05)
    ax_r.set_xlabel("r (mm)")
    ax_r.set_ylabel(r"$\omega/\omega_0$")
    ax_r.set_title("(a) mid-plane $z = H/2$")
    ax_z.set_xlim(-0.03, 1.05)
    ax_z.set_ylim(0.0, max(d["zf"][-1] for d in runs) * MM)
    ax_z.set_xlabel(r"$\omega/\omega_0$")
    ax_z.set_ylabel("z (mm)")
    ax_z.set_title(f"(b) vertical profile at $r = {R_VERTICAL:g}\\,R_S$"
                   + (f" = {R_VERTICAL * r_ss[0]:.3g} mm" if len(r_ss) == 1 else ""))
    for ax in (ax_r, ax_z):
        ax.grid(True, alpha=0.3)
    ax_r.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12),
                ncol=2 if any_fit or len(runs) > 3 else 1, frameon=False)
    if args.title:
        fig.suptitle(args.title)
    save(fig, out, args.dpi)
    return out


# ----------------------------------------------------------------------------------------------
# band summaries


def summary_point(path):
    """One band point (dict) from a run's summary.json."""
    try:
        with open(path) as fh:
            s = json.load(fh)
    except OSError as e:
        raise Fail(f"{path}: cannot read ({e.strerror or e})")
    except ValueError as e:
        raise Fail(f"{path}: not valid JSON ({e})")
    if not isinstance(s, dict):
        raise Fail(f"{path}: not a summary (not a JSON object)")
    h, r_s = finite(s.get("H_m")), finite(s.get("R_S_m"))
    if h is None or r_s is None or h <= 0 or r_s <= 0:
        raise Fail(f"{path}: no positive H_m and R_S_m (not a split-bottom summary?)")
    p = {"H": h, "R_S": r_s, "R_c": None, "delta": None, "ill": False,
         "name": os.path.basename(os.path.dirname(os.path.abspath(path)))}
    bf = s.get("band_fit")
    if isinstance(bf, dict):
        p["R_c"], p["delta"] = finite(bf.get("R_c_m")), finite(bf.get("delta_m"))
        p["ill"] = truthy(bf.get("ill_conditioned", False))
    return p


def csv_points(path):
    """The band points of a series table."""
    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as e:
        raise Fail(f"{path}: cannot read ({e.strerror or e})")
    except csv.Error as e:
        raise Fail(f"{path}: not a CSV table ({e})")
    if not rows:
        raise Fail(f"{path}: no rows")
    cols = {k.strip(): k for k in rows[0].keys() if k is not None}

    def column(q):
        for name, scale in ((q, 1.0), (q + "_m", 1.0), (q + "_mm", 1e-3)):
            if name in cols:
                return cols[name], scale
        raise Fail(f"{path}: no column {q} (or {q}_m, {q}_mm); columns: {', '.join(cols)}")

    spec = {q: column(q) for q in ("H", "R_c", "delta", "R_S")}
    ill_col = cols.get("ill_conditioned")
    name_col = cols.get("label") or cols.get("case") or cols.get("name")
    pts = []
    for i, row in enumerate(rows):
        p = {}
        for q, (col, scale) in spec.items():
            v = finite((row.get(col) or "").strip() or None)
            p[q] = v * scale if v is not None else None
        if p["H"] is None or p["R_S"] is None or p["H"] <= 0 or p["R_S"] <= 0:
            raise Fail(f"{path}: row {i + 2}: no positive H and R_S")
        if p["R_S"] > 1.0:
            warn(f"{path}: R_S = {p['R_S']:g} m looks like millimetres; name the columns *_mm")
        p["ill"] = truthy(row.get(ill_col, "")) if ill_col else False
        p["name"] = (row.get(name_col) or "").strip() if name_col else ""
        pts.append(p)
    return pts


def band_series(inputs, user_labels):
    """[(label, points)]: one series per series table, plus one for all loose summaries."""
    tables, loose = [], []
    for inp in inputs:
        if not os.path.exists(inp):
            raise Fail(f"{inp}: no such file or directory")
        if os.path.isdir(inp):
            if os.path.isfile(os.path.join(inp, "series.csv")):
                tables.append(os.path.join(inp, "series.csv"))
            elif os.path.isfile(os.path.join(inp, "summary.json")):
                loose.append(os.path.join(inp, "summary.json"))
            else:
                raise Fail(f"{inp}: directory without series.csv or summary.json")
        elif inp.lower().endswith(".csv"):
            tables.append(inp)
        elif inp.lower().endswith((".h5", ".hdf5")):
            raise Fail(f"{inp}: bands reads summary.json or series.csv files, not results (.h5)")
        else:
            loose.append(inp)
    series = []
    for t in tables:
        label = os.path.basename(os.path.dirname(os.path.abspath(t)))
        series.append((label, csv_points(t)))
    if loose:
        series.append(("runs" if tables else "", [summary_point(s) for s in loose]))
    if user_labels is not None:
        if len(user_labels) != len(series):
            raise Fail(f"--labels: {len(user_labels)} label(s) for {len(series)} series "
                       f"({len(tables)} table(s){', 1 set of summaries' if loose else ''})")
        series = [(lab, pts) for lab, (_, pts) in zip(user_labels, series)]
    return series


class PlainLogFormatter(LogFormatter):
    """Log-axis labels as plain numbers (0.3, 20) instead of 3e-01 / 3 x 10^-1."""

    def _num_to_string(self, x, vmin, vmax):
        return f"{x:.3g}"


def log_range(values, default):
    v = [x for x in values if x is not None and x > 0]
    if not v:
        return default
    return min(v) / 1.25, max(v) * 1.25


def cmd_bands(args):
    series = band_series(args.inputs, args.labels)
    if args.output:
        out = args.output
    else:
        dirs = [os.path.abspath(i) if os.path.isdir(i) else os.path.dirname(os.path.abspath(i))
                for i in args.inputs]
        out = os.path.join(os.path.commonpath(dirs), "bands.png")
    fig, (ax_c, ax_d) = plt.subplots(1, 2, figsize=(11.5, 5.0), constrained_layout=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    markers = "osD^v<>p"
    multi = len(series) > 1
    notes = {"ill": [], "centre": [], "width": [], "nofit": []}
    xs_c, xs_d, n_plotted = [], [], 0
    for i, (label, pts) in enumerate(series):
        c, m = colours[i % len(colours)], markers[i % len(markers)]
        first = True
        for p in sorted(pts, key=lambda q: q["H"]):
            who = f"H = {p['H'] * MM:.3g} mm" + (f" ({label})" if multi and label else "")
            if p["R_c"] is None and p["delta"] is None:
                notes["nofit"].append(who)
                continue
            kw = dict(color=c, marker=m, ms=7, ls="none", mec=c,
                      mfc="none" if p["ill"] else c, mew=1.4)
            if first:
                kw["label"] = label or "runs"
                first = False
            if p["ill"]:
                notes["ill"].append(who)
            x_c = p["H"] / p["R_S"]
            y_c = (p["R_S"] - p["R_c"]) / p["R_S"] if p["R_c"] is not None else None
            if y_c is not None and y_c > 0:
                ax_c.plot([x_c], [y_c], **kw)
                xs_c.append(x_c)
                n_plotted += 1
            else:
                notes["centre"].append(who)
            kw.pop("label", None)
            if p["delta"] is not None and p["delta"] > 0:
                ax_d.plot([p["H"] * MM], [p["delta"] * MM], **kw)
                xs_d.append(p["H"] * MM)
                n_plotted += 1
            else:
                notes["width"].append(who)
    if n_plotted == 0:
        plt.close(fig)
        raise Fail("no band fit with R_c < R_S or delta > 0 to plot "
                   f"({sum(len(p) for _, p in series)} run(s) read)")
    x = np.geomspace(*log_range(xs_c, (0.2, 1.2)), 100)
    ax_c.plot(x, 0.5 * x ** 2.5, "k--", lw=1.2, label=r"$0.5\,(H/R_S)^{5/2}$ (literature)")
    x = np.geomspace(*log_range(xs_d, (10.0, 60.0)), 100)
    ax_d.plot(x, 1.4 * x ** (2.0 / 3.0), "k--", lw=1.2,
              label=r"$1.4\,H^{2/3}$ (mm, literature)")
    for ax in (ax_c, ax_d):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.25)
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_formatter(PlainLogFormatter())
            axis.set_minor_formatter(PlainLogFormatter(labelOnlyBase=False))
    ax_c.set_xlabel(r"$H/R_S$")
    ax_c.set_ylabel(r"$(R_S - R_c)/R_S$")
    ax_c.set_title("(a) displacement of the band centre")
    ax_d.set_xlabel("H (mm)")
    ax_d.set_ylabel(r"$\delta$ (mm)")
    ax_d.set_title(r"(b) band width $\delta$")
    ax_c.legend(fontsize=8, loc="upper left")
    ax_d.legend(fontsize=8, loc="upper left")
    foot = []
    if notes["ill"]:
        foot.append("open markers: ill-conditioned erf fit at " + ", ".join(notes["ill"]))
    if notes["centre"]:
        foot.append("not in (a) (R_c >= R_S or no R_c): " + ", ".join(notes["centre"]))
    if notes["width"]:
        foot.append(r"not in (b) ($\delta$ <= 0 or none): " + ", ".join(notes["width"]))
    if notes["nofit"]:
        foot.append("no band fit: " + ", ".join(notes["nofit"]))
    if foot:
        fig.get_layout_engine().set(rect=(0, 0.035 * len(foot) + 0.01, 1, 1 - 0.035 * len(foot) - 0.01))
        fig.text(0.01, 0.01, "\n".join(foot), ha="left", va="bottom", fontsize=8, wrap=True)
    if args.title:
        fig.suptitle(args.title)
    save(fig, out, args.dpi)
    return out


# ----------------------------------------------------------------------------------------------


def save(fig, out, dpi):
    try:
        fig.savefig(out, dpi=dpi)
    except OSError as e:
        raise Fail(f"{out}: cannot write ({e.strerror or e})")
    finally:
        plt.close(fig)



def parser():
    p = argparse.ArgumentParser(prog="plot_fields.py",
                                description="Plot 2D split-bottom shear cell results of ngf.")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--dpi", type=int, default=130, help="image resolution (default 130)")
    sub = p.add_subparsers(dest="cmd", metavar="COMMAND", required=True)

    s = sub.add_parser("map", parents=[common], help="omega/omega0 map of one result")
    s.add_argument("file", metavar="RESULT.h5")
    s.add_argument("-o", "--output", metavar="OUT.png")
    s.add_argument("--title")
    s.add_argument("--no-clabel", action="store_true", help="no labels on the contour lines")
    s.set_defaults(func=cmd_map)

    s = sub.add_parser("row", parents=[common], help="a row of maps for a series")
    s.add_argument("files", nargs="+", metavar="RESULT.h5")
    s.add_argument("-o", "--output", metavar="OUT.png")
    s.add_argument("--labels", nargs="+", metavar="LABEL", help="panel titles, one per file")
    s.add_argument("--title")
    s.set_defaults(func=cmd_row)

    s = sub.add_parser("profiles", parents=[common], help="mid-plane and r = 0.8 R_S profiles")
    s.add_argument("files", nargs="+", metavar="RESULT.h5")
    s.add_argument("-o", "--output", metavar="OUT.png")
    s.add_argument("--labels", nargs="+", metavar="LABEL", help="legend entries, one per file")
    s.add_argument("--no-fit", action="store_true", help="do not draw the erf fits from summary.json")
    s.add_argument("--title")
    s.set_defaults(func=cmd_profiles)

    s = sub.add_parser("bands", parents=[common], help="band centre and width over a height series")
    s.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="summary.json, series.csv, or a directory holding one")
    s.add_argument("-o", "--output", metavar="OUT.png")
    s.add_argument("--labels", nargs="+", metavar="LABEL", help="series names, one per series")
    s.add_argument("--title")
    s.set_defaults(func=cmd_bands)
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = args.func(args)
    except Fail as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 1
    except Exception as e:  # no tracebacks for the user; say what broke
        print(f"{PROG}: error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
