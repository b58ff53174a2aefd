#!/usr/bin/python3
"""Draw the work-precision diagrams of `ngf bench --wp` (log error against log time).

Usage:
  scripts/plot_bench.py DIR [--x time|floor]

  DIR           directory holding the CSV files written by `ngf bench --wp`
  --x time      x axis = min_wall_s, the best wall time in seconds (default)
  --x floor     x axis = ratio_to_floor, the time in units of one Jacobian
                factorisation + solve on the same grid

For each CSV present in DIR a PNG of the same stem is written beside it:

  wp_steady.csv    -> wp_steady.png     grid-refinement sweep, error against the
                      continuum reference; one column per case, rows err_w and
                      err_scalar, one line per strategy (points in the order of
                      increasing unknowns), the sequencing points labelled with
                      their grid
  wp_solver.csv    -> wp_solver.png     solver controls (ftol, ss_tol, ...) on one
                      grid per case, error against the converged discrete steady
                      state; rows err_w and err_g, every point labelled with the
                      value of the swept control
  wp_probes.csv    -> wp_probes.png     2D cases: probe error of the grid value and
                      of the in-run Richardson value, and the estimate, over the
                      grid; on the time axis also the recorded P2 finite-element
                      peer and the targets of issue 11; second row: the torque's
                      relative error, grid value and extrapolated
  wp_transient.csv -> wp_transient.png  IDA rtol sweep, error at fixed output
                      times against an rtol = 1e-10 run; one panel per case, lines
                      err_w and err_g, points labelled with rtol, and the dashed
                      line error = rtol

Rows whose status is not `ok`, or whose time is not a finite positive number,
are not drawn; neither are single errors that are nan, inf or negative (the
counts are printed per file). An error of exactly 0 is drawn at 1e-16.
A missing CSV is skipped with a note. The written PNG paths are printed.
Exit status: 0 on success, 2 if DIR is missing or holds none of the CSV files,
1 if a CSV could not be read (the others are still drawn).
"""
import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ZERO_FLOOR = 1e-16  # where an error of exactly 0 is drawn
ANNOTATE_STRATEGY = "sequencing"  # wp_steady: the strategy whose points get their grid as label
MARKERS = "os^Dv<>pPX*h"

X_AXES = {
    "time": ("min_wall_s", "min wall time (s)"),
    "floor": ("ratio_to_floor", "time / (one Jacobian factorisation + solve)"),
}

COLUMNS = {
    "wp_steady": ["case", "scene", "strategy", "grid", "unknowns", "min_wall_s", "floor_s", "ratio_to_floor",
                  "err_w", "err_g", "err_scalar", "scalar", "status"],
    "wp_solver": ["case", "scene", "grid", "strategy", "parameter", "value", "min_wall_s", "floor_s",
                  "ratio_to_floor", "err_w", "err_g", "status"],
    "wp_transient": ["case", "scene", "grid", "rtol", "min_wall_s", "floor_s", "ratio_to_floor", "ida_steps",
                     "err_w", "err_g", "status"],
    "wp_probes": ["case", "scene", "grid", "unknowns", "min_wall_s", "floor_s", "ratio_to_floor", "err_probe",
                  "err_richardson", "estimate", "err_torque", "err_torque_extrapolated", "status"],
}

# The P2 finite-element peer of issue 11 (FEniCS, monotone Newton with MUMPS, P2 x P2; H = 50 mm
# unconfined, linear split of width d): recorded, not recomputed here. (h in mm, solve s, error)
# with the error max over the four default probes of |omega/omega0 - truth|, its truth a Richardson
# value of ngf's that agrees with this benchmark's probe reference to 1e-6. Drawn on the time axis
# of the split_bottom panel only (it has no floor of ngf's).
P2_PEER = {"split_bottom": [(2.5, 0.25, 1.0e-3), (1.25, 1.28, 4.2e-5), (0.625, 7.98, 1.5e-5), (0.3125, 76.0, 9e-6)]}
# The targets of issue 11 (error, seconds): probe error <= 1e-4 in 0.15 s, 3e-5 in 0.5 s, 1e-5 in 2 s.
PROBE_TARGETS = [(1e-4, 0.15), (3e-5, 0.5), (1e-5, 2.0)]


class Fail(Exception):
    """A user-facing error: message and exit status."""

    def __init__(self, msg, status=1):
        super().__init__(msg)
        self.status = status


def number(text):
    """The float of a CSV field; nan for an empty or unparsable one."""
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def error_value(text):
    """An error for a log axis: None if it is not drawable, ZERO_FLOOR for exactly 0."""
    v = number(text)
    if not math.isfinite(v) or v < 0:
        return None
    return ZERO_FLOOR if v == 0 else v


def read_csv(path, stem, xcol):
    """All rows of one CSV (as dicts of stripped strings), the drawable ones (with the x value
    in '_x') and the skip counts."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        header = [h.strip() for h in (reader.fieldnames or [])]
        missing = [c for c in COLUMNS[stem] if c not in header]
        if missing:
            raise Fail(f"{path}: missing column(s) {', '.join(missing)} (header: {','.join(header) or 'empty'})")
        reader.fieldnames = header
        all_rows = [{k: (v or "").strip() for k, v in raw.items() if k is not None} for raw in reader]
    all_rows = [r for r in all_rows if any(r.values())]  # no blank lines
    rows, skipped = [], {"status not ok": 0, f"{xcol} not finite positive": 0}
    for row in all_rows:
        if row["status"] != "ok":
            skipped["status not ok"] += 1
            continue
        x = number(row[xcol])
        if not (math.isfinite(x) and x > 0):
            skipped[f"{xcol} not finite positive"] += 1
            continue
        rows.append(dict(row, _x=x))
    return all_rows, rows, skipped


def ordered(values):
    """The distinct values in the order of first appearance."""
    return list(dict.fromkeys(values))


def style_map(names):
    """A fixed colour and marker per strategy name, the same in every panel of a figure."""
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    return {n: (colours[i % len(colours)], MARKERS[i % len(MARKERS)]) for i, n in enumerate(names)}


def make_figure(nrows, ncols):
    """A grid of panels, sized by their number."""
    fig, axes = plt.subplots(nrows, ncols, figsize=(max(4.4 * ncols, 6.8), 3.6 * nrows + 0.4), squeeze=False)
    return fig, axes


def finish(fig, axes, title, out):
    """Log axes, grids, one legend for the whole figure on the right, title; writes the PNG."""
    for ax in axes.flat:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.grid(True, which="major", alpha=0.4)
        ax.grid(True, which="minor", alpha=0.12)
        if not ax.lines:
            ax.text(0.5, 0.5, "no valid points", transform=ax.transAxes, ha="center", va="center", color="grey")
        elif any(min(line.get_ydata(), default=1) <= ZERO_FLOOR for line in ax.lines):
            ax.axhline(ZERO_FLOOR, color="grey", ls=":", lw=0.8)
            ax.annotate(f"error = 0, drawn at {ZERO_FLOOR:g}", xy=(0.99, ZERO_FLOOR),
                        xycoords=("axes fraction", "data"), xytext=(0, 2), textcoords="offset points",
                        ha="right", va="bottom", fontsize=6, color="grey")
    seen = {}  # each label once, over all panels
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(lab, h)
    width, height = fig.get_size_inches()
    right = 1.0
    if seen:
        leg = fig.legend(list(seen.values()), list(seen.keys()), loc="center right", fontsize=8, frameon=True)
        extra = leg.get_window_extent(fig.canvas.get_renderer()).width / fig.dpi + 0.15
        fig.set_size_inches(width + extra, height)
        right = 1.0 - extra / (width + extra)
    fig.suptitle(title, fontsize=12)
    fig.tight_layout(rect=(0, 0, right, 1.0 - 0.3 / height))
    fig.savefig(out, dpi=120)
    plt.close(fig)


def annotate(ax, x, y, text, colour):
    ax.annotate(text, (x, y), xytext=(3, 3), textcoords="offset points", fontsize=6, color=colour, alpha=0.9)


def draw_series(ax, pts, colour, marker, label, labels_of=None):
    """One line with markers; pts: list of (x, y, row). Returns the line (or None if empty)."""
    if not pts:
        return None
    (line,) = ax.plot([p[0] for p in pts], [p[1] for p in pts], "-", marker=marker, color=colour, ms=5, lw=1.3,
                      label=label)
    if labels_of:
        for x, y, row in pts:
            annotate(ax, x, y, labels_of(row), colour)
    return line


def points(rows, ycol, notdrawn):
    """(x, error, row) of the rows whose error in ycol is drawable; counts the others in notdrawn."""
    out = []
    for r in rows:
        y = error_value(r[ycol])
        if y is None:
            notdrawn[ycol] = notdrawn.get(ycol, 0) + 1
        else:
            out.append((r["_x"], y, r))
    return out


def value_label(row, key):
    v = number(row[key])
    return f"{v:.0e}" if math.isfinite(v) else row[key]


def grid_size(row):
    """Sort key of a steady row: unknowns, else the product of the grid string (80x40 -> 3200)."""
    u = number(row["unknowns"])
    if math.isfinite(u):
        return u
    try:
        return math.prod(int(n) for n in row["grid"].lower().split("x"))
    except ValueError:
        return math.inf


def plot_steady(all_rows, rows, xlabel, out, notdrawn):
    cases = ordered(r["case"] for r in all_rows)
    styles = style_map(ordered(r["strategy"] for r in all_rows))
    fig, axes = make_figure(2, len(cases))
    for j, case in enumerate(cases):
        crows = sorted((r for r in rows if r["case"] == case), key=grid_size)
        strategies = ordered(r["strategy"] for r in crows)
        # label the grids along the sequencing line, or along the first strategy if there is none
        tagged = ANNOTATE_STRATEGY if ANNOTATE_STRATEGY in strategies else (strategies[0] if strategies else None)
        scalars = ordered(r["scalar"] for r in all_rows if r["case"] == case and r["scalar"])
        scene = ordered(r["scene"] for r in all_rows if r["case"] == case)
        for i, ycol in enumerate(("err_w", "err_scalar")):
            ax = axes[i, j]
            for s in strategies:
                colour, marker = styles[s]
                pts = points([r for r in crows if r["strategy"] == s], ycol, notdrawn)
                draw_series(ax, pts, colour, marker, s, (lambda r: r["grid"]) if s == tagged else None)
            ax.set_xlabel(xlabel)
        axes[0, j].set_title(f"{case} ({', '.join(scene)})" if scene else case, fontsize=10)
        axes[0, j].set_ylabel("err_w: max |w - w_ref| / w_wall")
        axes[1, j].set_ylabel(f"rel. error of {' / '.join(scalars) or 'scalar'}")
    finish(fig, axes, "work-precision: grid refinement against the continuum reference", out)


def plot_solver(all_rows, rows, xlabel, out, notdrawn):
    cases = ordered(r["case"] for r in all_rows)
    names = ordered(r["strategy"] for r in all_rows)
    styles = style_map(names)
    params = {s: ordered(r["parameter"] for r in all_rows if r["strategy"] == s and r["parameter"]) for s in names}
    fig, axes = make_figure(2, len(cases))
    for j, case in enumerate(cases):
        crows = [r for r in rows if r["case"] == case]
        grids = ordered(r["grid"] for r in all_rows if r["case"] == case)
        for i, ycol in enumerate(("err_w", "err_g")):
            ax = axes[i, j]
            for s in ordered(r["strategy"] for r in crows):
                colour, marker = styles[s]
                label = f"{s} ({', '.join(params[s])})" if params[s] else s
                pts = points([r for r in crows if r["strategy"] == s], ycol, notdrawn)
                draw_series(ax, pts, colour, marker, label, lambda r: value_label(r, "value"))
            ax.set_xlabel(xlabel)
        axes[0, j].set_title(f"{case}, grid {', '.join(grids)}", fontsize=10)
        axes[0, j].set_ylabel("err_w: max |w - w_conv| / w_wall")
        axes[1, j].set_ylabel("err_g: max |g - g_conv| / max g_conv")
    finish(fig, axes, "work-precision: solver controls against the converged discrete steady state", out)


def plot_transient(all_rows, rows, xlabel, out, notdrawn):
    cases = ordered(r["case"] for r in all_rows)
    fig, axes = make_figure(1, len(cases))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, case in enumerate(cases):
        ax = axes[0, j]
        # loose to tight tolerance, so that the lines run from cheap to expensive
        crows = sorted((r for r in rows if r["case"] == case), key=lambda r: -number(r["rtol"]))
        grids = ordered(r["grid"] for r in all_rows if r["case"] == case)
        rtol_label = lambda r: value_label(r, "rtol")  # noqa: E731
        draw_series(ax, points(crows, "err_w", notdrawn), colours[0], "o", "err_w (max |w - w_ref| / w_wall)",
                    rtol_label)
        draw_series(ax, points(crows, "err_g", notdrawn), colours[1], "s", "err_g (max |g - g_ref| / max g_ref)")
        ref = [(r["_x"], number(r["rtol"])) for r in crows]
        ref = [(x, t) for x, t in ref if math.isfinite(t) and t > 0]
        if ref:
            ax.plot([p[0] for p in ref], [p[1] for p in ref], "k--", lw=1, alpha=0.7, label="error = rtol")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("error at the output times")
        ax.set_title(f"{case}, grid {', '.join(grids)}", fontsize=10)
    finish(fig, axes, "work-precision: IDA tolerance sweep against an rtol = 1e-10 run", out)


def plot_probes(all_rows, rows, xlabel, out, notdrawn):
    cases = ordered(r["case"] for r in all_rows)
    fig, axes = make_figure(2, len(cases))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    on_time = xlabel == X_AXES["time"][1]
    for j, case in enumerate(cases):
        ax = axes[0, j]
        crows = sorted((r for r in rows if r["case"] == case), key=grid_size)
        draw_series(ax, points(crows, "err_probe", notdrawn), colours[0], "o", "ngf: grid value",
                    lambda r: r["grid"])
        draw_series(ax, points(crows, "err_richardson", notdrawn), colours[1], "s",
                    "ngf: in-run Richardson value")
        draw_series(ax, points(crows, "estimate", notdrawn), colours[0], "", "ngf: estimate of the grid value's error")
        if ax.lines:
            ax.lines[-1].set_linestyle(":")
        if on_time and case in P2_PEER:
            pts = P2_PEER[case]
            ax.plot([p[1] for p in pts], [p[2] for p in pts], "k-", marker="D", ms=5, lw=1.0,
                    label="P2 finite elements (recorded peer)")
            for h, t, e in pts:
                annotate(ax, t, e, f"h {h:g} mm", "k")
            for e, t in PROBE_TARGETS:
                ax.plot([t], [e], marker="*", color="red", ms=9, ls="none", label="issue 11 targets")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("max over probes |w/w_wall - ref|")
        ax.set_title(case, fontsize=10)
        ax = axes[1, j]
        draw_series(ax, points(crows, "err_torque", notdrawn), colours[2], "o", "torque: grid value",
                    lambda r: r["grid"])
        draw_series(ax, points(crows, "err_torque_extrapolated", notdrawn), colours[3], "s",
                    "torque: extrapolated (torque_extrapolation)")
        if on_time:
            ax.plot([2.0], [1e-4], marker="*", color="red", ms=9, ls="none", label="issue 11 targets")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("relative error of torque_drive_Nm")
    finish(fig, axes, "work-precision: probe values and torque against the reference", out)


PLOTS = {"wp_steady": plot_steady, "wp_solver": plot_solver, "wp_transient": plot_transient,
         "wp_probes": plot_probes}


def process(directory, stem, xcol, xlabel):
    """Draw one CSV; returns the PNG path."""
    path = os.path.join(directory, stem + ".csv")
    # all rows (also the failed ones) give the case and strategy lists, so that a case whose
    # rows all failed still gets its (empty) panel and the colours stay the same
    all_rows, rows, skipped = read_csv(path, stem, xcol)
    total = len(all_rows)
    if total == 0:
        raise Fail(f"{path}: no data rows")
    notdrawn = {}
    out = os.path.join(directory, stem + ".png")
    PLOTS[stem](all_rows, rows, xlabel, out, notdrawn)
    nskip = sum(skipped.values())
    why = ", ".join(f"{k}: {n}" for k, n in skipped.items() if n)
    msg = f"{stem}.csv: {total - nskip} of {total} rows drawn"
    msg += f", {nskip} skipped ({why})" if nskip else ", none skipped"
    if notdrawn:
        msg += "; errors not drawn (nan/inf/negative): " + ", ".join(f"{k}: {n}" for k, n in notdrawn.items())
    print(msg)
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dir", metavar="DIR", help="directory with the wp_*.csv files of `ngf bench --wp`")
    p.add_argument("--x", choices=list(X_AXES), default="time",
                   help="x axis: min_wall_s in seconds (time, default) or ratio_to_floor (floor)")
    args = p.parse_args(argv)
    if not os.path.isdir(args.dir):
        print(f"plot_bench: {args.dir}: no such directory", file=sys.stderr)
        return 2
    present = [s for s in PLOTS if os.path.isfile(os.path.join(args.dir, s + ".csv"))]
    if not present:
        print(f"plot_bench: {args.dir}: none of {', '.join(s + '.csv' for s in PLOTS)} found "
              "(written by `ngf bench --wp`)", file=sys.stderr)
        return 2
    xcol, xlabel = X_AXES[args.x]
    status = 0
    for stem in PLOTS:
        if stem not in present:
            print(f"plot_bench: note: {os.path.join(args.dir, stem + '.csv')} not found, skipped")
            continue
        try:
            out = process(args.dir, stem, xcol, xlabel)
        except Fail as e:
            print(f"plot_bench: {e}", file=sys.stderr)
            status = max(status, e.status)
            continue
        except (OSError, csv.Error, ValueError) as e:
            print(f"plot_bench: {stem}.csv: {e}", file=sys.stderr)
            status = 1
            continue
        print(out)
    return status


if __name__ == "__main__":
    sys.exit(main())
