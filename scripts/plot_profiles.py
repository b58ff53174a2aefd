#!/usr/bin/python3
"""Plot the 1D profiles of an ngf result file (see docs/output.md).

Three panels side by side, all against the spatial coordinate (/grid/centres,
y or r, in mm):

  1. normalised velocity  w / w_wall   (/fields/w_norm)
  2. granular fluidity    g [1/s]      (/fields/g, log axis; values <= 0 masked)
  3. stress ratio         mu           (/fields/mu), dashed line at mu_s

Usage:
  scripts/plot_profiles.py RESULT.h5 [MORE.h5 ...] [-o OUT.png] [--local]
                           [--series] [--title TEXT]

  -o OUT.png   output image (default: first RESULT with suffix -> _profiles.png)
  --local      overlay the local (A = 0) solution from /local as dashed lines;
               the run must have been made with --set output.local_solution=true
  --series     overlay up to 6 evenly spaced snapshots from /series (transient
               runs), coloured by time, with a colour bar
  --title TEXT replace the automatic title (scene / form / mode)

Several files are overlaid, one colour per file, labelled by file stem and scene.
A run that did not converge or ended arrested gets a warning in the title.
Exit status: 0 on success, 2 if --local/--series data are missing, 1 otherwise.
"""
import argparse
import os
import sys

import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import h5py  # noqa: E402

MAX_SNAPSHOTS = 6


class Fail(Exception):
    """A user-facing error: message and exit status."""

    def __init__(self, msg, status=1):
        super().__init__(msg)
        self.status = status


def attr(obj, name, default=None):
    """Read an HDF5 attribute as a plain Python str / number."""
    if name not in obj.attrs:
        return default
    val = obj.attrs[name]
    if isinstance(val, bytes):
        return val.decode()
    if isinstance(val, np.ndarray) and val.size == 1:
        val = val.reshape(()).item()
    if isinstance(val, np.generic):
        val = val.item()
    return val.decode() if isinstance(val, bytes) else val


def read(f, path, n, label):
    """Read a 1D dataset of length n."""
    if path not in f:
        raise Fail(f"{label}: missing dataset {path}")
    data = np.asarray(f[path][()], dtype=float)
    if data.shape != (n,):
        raise Fail(f"{label}: {path} has shape {data.shape}, expected ({n},)")
    return data


def load(path, want_local, want_series):
    """Load everything the plot needs from one result file into a dict."""
    if not os.path.isfile(path):
        raise Fail(f"{path}: no such file")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise Fail(f"{path}: not an HDF5 file")
    with f:
        if "fields/w_norm" not in f or "grid/centres" not in f:
            raise Fail(f"{path}: not an ngf result (no /fields/w_norm or /grid/centres)")
        x = np.asarray(f["grid/centres"][()], dtype=float)
        n = x.shape[0]
        d = {"path": path, "stem": os.path.splitext(os.path.basename(path))[0], "x": x}
        for key in ("scene", "form", "mode", "state", "coordinate", "w_name"):
            d[key] = str(attr(f, key, ""))
        d["mu_s"] = attr(f, "mu_s")
        d["w_wall"] = attr(f, "w_wall")
        d["converged"] = attr(f, "converged", 1)
        d["g_unit"] = str(attr(f["fields/g"], "unit", "1/s")) if "fields/g" in f else "1/s"
        for name in ("w_norm", "g", "mu"):
            d[name] = read(f, "fields/" + name, n, path)
        if want_local:
            if "local" not in f:
                raise Fail(f"{path}: no /local group; rerun with "
                           "--set output.local_solution=true to get the local solution", 2)
            d["local"] = {name: read(f, "local/" + name, n, path)
                          for name in ("w_norm", "g", "mu")}
        if want_series:
            if not all(k in f for k in ("series/time", "series/w", "series/g")):
                raise Fail(f"{path}: no /series/time, /series/w, /series/g "
                           "(only transient runs write snapshots)", 2)
            t = np.asarray(f["series/time"][()], dtype=float).ravel()
            sw = np.asarray(f["series/w"][()], dtype=float)
            sg = np.asarray(f["series/g"][()], dtype=float)
            if sw.shape != (t.size, n) or sg.shape != (t.size, n):
                raise Fail(f"{path}: /series/w or /series/g shape is not (nt={t.size}, n={n})")
            if not d["w_wall"]:
                raise Fail(f"{path}: w_wall attribute missing or zero, cannot normalise /series/w")
            pick = np.unique(np.linspace(0, t.size - 1, min(MAX_SNAPSHOTS, t.size)).round().astype(int))
            d["series"] = {"t": t[pick], "w_norm": sw[pick] / d["w_wall"], "g": sg[pick]}
    return d


def positive(a):
    """Mask values <= 0 (and non-finite ones) for a log axis."""
    return np.ma.masked_where(~np.isfinite(a) | (a <= 0), a)


def joined(runs, key):
    """The distinct values of an attribute over all runs, '/'-joined."""
    vals = [r[key] for r in runs if r[key]]
    return "/".join(dict.fromkeys(vals))


def make_title(runs, user_title):
    title = user_title or ", ".join(v for v in (joined(runs, k) for k in ("scene", "form", "mode")) if v)
    warnings = []
    for r in runs:
        problems = []
        if r["converged"] == 0:
            problems.append("NOT CONVERGED")
        if r["state"] == "arrested":
            problems.append("ARRESTED (g -> 0)")
        if problems:
            who = f"{r['stem']}: " if len(runs) > 1 else ""
            warnings.append(who + ", ".join(problems))
    return title, warnings


def plot(runs, out, user_title):
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), sharex=True, constrained_layout=True)
    ax_w, ax_g, ax_mu = axes
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    multi = len(runs) > 1
    stems = [r["stem"] for r in runs]
    if len(set(stems)) < len(stems):  # e.g. out/a/case.h5 and out/b/case.h5
        for r in runs:
            r["stem"] = os.path.join(os.path.basename(os.path.dirname(os.path.abspath(r["path"]))), r["stem"])

    series_runs = [r for r in runs if "series" in r]
    if series_runs:
        times = np.concatenate([r["series"]["t"] for r in series_runs])
        # output times of a start-up are usually log-spaced: colour by log time when they are positive
        pos = times[times > 0]
        if pos.size and pos.max() > 10 * pos.min():
            norm = matplotlib.colors.LogNorm(pos.min(), pos.max())
        else:
            norm = matplotlib.colors.Normalize(times.min(), times.max() if times.max() > times.min() else times.min() + 1)
        cmap = plt.get_cmap("viridis")

    for i, r in enumerate(runs):
        c = colours[i % len(colours)]
        x = r["x"] * 1e3
        label = f"{r['stem']} ({r['scene']})" if multi else "nonlocal"
        if "series" in r:
            s = r["series"]
            for k, t in enumerate(s["t"]):
                kw = dict(color=cmap(norm(t)), lw=0.8, alpha=0.9)
                ax_w.plot(x, s["w_norm"][k], **kw)
                ax_g.plot(x, positive(s["g"][k]), **kw)
        ax_w.plot(x, r["w_norm"], color=c, lw=2, label=label)
        ax_g.plot(x, positive(r["g"]), color=c, lw=2, label=label)
        ax_mu.plot(x, r["mu"], color=c, lw=2, label=label)
        if "local" in r:
            loc = r["local"]
            llabel = f"{r['stem']} local (A = 0)" if multi else "local (A = 0)"
            kw = dict(color=c, lw=1.5, ls="--", label=llabel)
            ax_w.plot(x, loc["w_norm"], **kw)
            ax_g.plot(x, positive(loc["g"]), **kw)
            ax_mu.plot(x, loc["mu"], **kw)

    for mu_s in dict.fromkeys(r["mu_s"] for r in runs if r["mu_s"] is not None):
        ax_mu.axhline(mu_s, color="k", ls="--", lw=1)
        ax_mu.annotate(rf"$\mu_s$ = {mu_s:g}", xy=(0.98, mu_s), xycoords=("axes fraction", "data"),
                       xytext=(0, 3), textcoords="offset points", ha="right", va="bottom", fontsize=10)

    coord = joined(runs, "coordinate") or "x"
    w_name = joined(runs, "w_name") or "w"
    w_name = {"v_x": "$v_x$", "omega": r"$\omega$"}.get(w_name, w_name)
    for ax in axes:
        ax.set_xlabel(f"{coord} (mm)")
        ax.grid(True, alpha=0.3)
    ax_w.set_ylabel(rf"$w / w_\mathrm{{wall}}$   ($w$ = {w_name})   [-]")
    ax_g.set_ylabel(f"fluidity $g$   [{runs[0]['g_unit']}]")
    ax_mu.set_ylabel(r"stress ratio $\mu = \tau / P$   [-]")
    ax_w.set_title("normalised velocity")
    ax_g.set_title("granular fluidity")
    ax_mu.set_title("stress ratio")
    g_all = [r["g"] for r in runs] + [r["local"]["g"] for r in runs if "local" in r]
    if any(positive(g).count() for g in g_all):
        ax_g.set_yscale("log")
    else:
        ax_g.text(0.5, 0.5, "no positive g to plot", transform=ax_g.transAxes, ha="center")
    if any(line.get_label()[:1] != "_" for line in ax_w.lines):
        ax_w.legend(fontsize=8, loc="best")
    if series_runs:
        sm = matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)
        fig.colorbar(sm, ax=axes, shrink=0.9, pad=0.01, label="snapshot time t [s]")

    title, warnings = make_title(runs, user_title)
    if warnings:
        title += "\nWARNING: " + "; ".join(warnings)
    fig.suptitle(title, color="red" if warnings else "black", fontsize=12,
                 fontweight="bold" if warnings else "normal")
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description="Plot w/w_wall, g and mu profiles of ngf result files.")
    p.add_argument("files", nargs="+", metavar="RESULT.h5", help="ngf result file(s) to overlay")
    p.add_argument("-o", "--output", metavar="OUT.png", help="output image (default: <first>_profiles.png)")
    p.add_argument("--local", action="store_true", help="overlay the local (A = 0) solution from /local")
    p.add_argument("--series", action="store_true", help="overlay snapshots from /series (transient runs)")
    p.add_argument("--title", help="figure title (default: from scene/form/mode attributes)")
    args = p.parse_args(argv)
    try:
        runs = [load(path, args.local, args.series) for path in args.files]
        out = args.output or os.path.splitext(args.files[0])[0] + "_profiles.png"
        plot(runs, out, args.title)
    except Fail as e:
        print(f"plot_profiles: {e}", file=sys.stderr)
        return e.status
    except (OSError, KeyError, ValueError) as e:
        print(f"plot_profiles: {e}", file=sys.stderr)
        return 1
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
