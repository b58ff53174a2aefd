#!/usr/bin/python3
"""CTest check of scripts/plot_series.py (time series and frames of transient runs).

    tests/check_plot_series.py NGF WORKDIR

Runs small transient cases with NGF into WORKDIR/runs (a 1D annulus, a 20 x 10 split-bottom
cell to its steady state, a steady split-bottom run, an annulus without snapshots), builds
protocol-shaped copies of the two transients (the datasets of a staged drive schedule:
/series/stage, entry, wall_travel, drive_*, dome_height, /stages and "stages" in summary.json;
see make_protocol), and runs the script on all four with --frames --gif (and --log-time,
--x travel on the copies).  Checks: every file is there, the PNGs are valid images of the
documented size (frames 8 x 4.5 in at --dpi, series.png and band.png 9 in wide) and not blank,
the 2D frames show the map (red and blue), the GIF has one frame per selected snapshot, and
the errors: a steady result, a missing path, a failed run's error record, --frames without
snapshots and a bad --every exit 2 with a message.  About 15 s of CPU.
"""
import json
import os
import shutil
import subprocess
import sys
import time

import h5py
import numpy as np
from PIL import Image

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(REPO, "scripts", "plot_series.py")
DPI = 60                      # small images: fast; sizes scale with it
FRAME_PX = (8 * DPI, int(round(4.5 * DPI)))
failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL:", msg, flush=True)


def ngf_run(ngf, case, out, *sets):
    cmd = [ngf, "run", os.path.join(REPO, "cases", case), "--out", out]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"ngf run {case} failed ({p.returncode}):\n{p.stderr}")
    return out


def plot(*args):
    p = subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


# ----------------------------------------------------------------------------------------------
# protocol-shaped copies of a real transient (the layout the staged drive schedules write)


def make_protocol(src_dir, dst_dir, stages, drive_key, drive_unit, travel_unit, dome=False):
    """Copies the result in src_dir to dst_dir as if a schedule of len(stages) stages had run.

    stages: [(name, n_rows, drive_start, drive_end, end_reason)].  Stage k replays the first
    n_rows entries of the source (its log-spaced times from 0) shifted to start where stage k-1
    ended, so the end of stage k-1 and the start of stage k share a time (different states, as
    after a drive jump).  Entry kinds: 1 at each stage's first entry, 2 at its last (3 when the
    stage ended early: end_reason "steady" / "arrest"), 0 between.  The drive is linear in time
    over a stage (held when start = end); w snapshots (and the flow rate) are scaled by
    drive / w_wall so that w / drive stays the source's w_norm, stresses, torques and max g by
    (drive / w_wall)^0.3; wall_travel integrates the drive (trapezoids)."""
    shutil.rmtree(dst_dir, ignore_errors=True)
    shutil.copytree(src_dir, dst_dir)
    with open(os.path.join(dst_dir, "summary.json")) as fh:
        summary = json.load(fh)
    h5 = os.path.join(dst_dir, summary["case"] + ".h5")
    with h5py.File(h5, "r+") as f:
        ser = f["series"]
        t_src = ser["time"][()]
        w_wall = float(f.attrs["w_wall"])
        names = [k for k in ser if ser[k].shape[:1] == t_src.shape]
        data = {k: ser[k][()] for k in names}
        units = {k: ser[k].attrs.get("unit", "") for k in names}
        rows, times, stage, entry, drive = [], [], [], [], []
        start, info = 0.0, []
        for k, (name, n, v0, v1, reason) in enumerate(stages):
            ts = t_src[:n]
            dur = ts[-1]
            for j in range(n):
                rows.append(j)
                times.append(start + ts[j])
                stage.append(k)
                entry.append(1 if j == 0 else (3 if reason in ("steady", "arrest") else 2)
                             if j == n - 1 else 0)
                drive.append(v0 + (v1 - v0) * (ts[j] / dur if dur > 0 else 1.0))
            info.append({"name": name, "start_s": start, "end_s": start + dur,
                         "end_reason": reason,
                         "time_to_steady_s": dur if reason == "steady" else -1.0})
            start += dur
        rows = np.array(rows)
        times, drive = np.array(times), np.array(drive)
        travel = np.zeros_like(times)
        for i in range(1, times.size):
            travel[i] = travel[i - 1] + 0.5 * (drive[i] + drive[i - 1]) * (times[i] - times[i - 1])
        for k in names:
            del ser[k]
            a = data[k][rows]
            if k == "time":
                a = times
            elif k == "w" or k == "flow_rate":
                a = a * (drive / w_wall).reshape((-1,) + (1,) * (a.ndim - 1))
            elif k in ("torque_drive", "torque_still", "torque_per_height", "wall_shear_stress",
                       "wall_stress_ratio", "max_g"):
                a = a * (drive / w_wall) ** 0.3      # some rate dependence: the stages differ
            ser.create_dataset(k, data=a).attrs["unit"] = units[k]
        for k, a, u in (("stage", np.array(stage, dtype=np.int32), "1"),
                        ("entry", np.array(entry, dtype=np.int32), "1"),
                        ("wall_travel", travel, travel_unit),
                        (drive_key, drive, drive_unit)):
            if k in ser:  # a real transient has them already (one stage): replace them
                del ser[k]
            ser.create_dataset(k, data=a).attrs["unit"] = u
        if dome:
            mg = ser["max_g"][()]
            h = float(f.attrs["H"]) * 0.25 * np.stack([mg / mg.max(), 0.6 * mg / mg.max()], 1)
            ds = ser.create_dataset("dome_height", data=h)
            ds.attrs["unit"] = "m"
            ds.attrs["r_over_R_S"] = np.array([0.5, 0.8])
        g = f.create_group("stages")
        g.create_dataset("start_s", data=[s["start_s"] for s in info])
        g.create_dataset("end_s", data=[s["end_s"] for s in info])
        g.create_dataset("time_to_steady_s", data=[s["time_to_steady_s"] for s in info])
        nt = times.size
    summary["stages"] = info
    with open(os.path.join(dst_dir, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    return nt


# ----------------------------------------------------------------------------------------------
# image checks


def check_png(path, width=None, height=None, min_height=None):
    if not os.path.isfile(path):
        fail(f"{path}: missing")
        return None
    try:
        with Image.open(path) as im:
            im.verify()
        im = Image.open(path)
        im.load()
    except Exception as e:
        fail(f"{path}: not a valid image ({e})")
        return None
    if im.format != "PNG":
        fail(f"{path}: format {im.format}, expected PNG")
    w, h = im.size
    if width is not None and w != width:
        fail(f"{path}: width {w}, expected {width}")
    if height is not None and h != height:
        fail(f"{path}: height {h}, expected {height}")
    if min_height is not None and h < min_height:
        fail(f"{path}: height {h} < {min_height}")
    a = np.asarray(im.convert("RGB"), dtype=float)
    ink = np.mean(np.any(a < 200, axis=2))       # fraction of pixels that are not near-white
    if a.std() < 10 or ink < 0.02:
        fail(f"{path}: looks blank (std {a.std():.1f}, {100 * ink:.1f} % ink)")
    return a


def colour_fraction(a, which):
    r, g, b = a[..., 0], a[..., 1], a[..., 2]
    if which == "red":
        m = (r > 150) & (r - b > 60) & (r - g > 40)
    else:
        m = (b > 120) & (b - r > 60)
    return float(np.mean(m))


def n_selected(nt, every):
    return len(range(0, nt, every)) + (0 if (nt - 1) % every == 0 else 1)


def check_plots(label, result, out, nt, every, two_d, extra=(), stderr_has=None):
    shutil.rmtree(out, ignore_errors=True)
    rc, so, se = plot(result, "--out", out, "--frames", "--gif", "--every", str(every),
                      "--dpi", str(DPI), *extra)
    if rc != 0:
        fail(f"{label}: plot_series exit {rc}: {se.strip()}")
        return
    if stderr_has is not None and stderr_has not in se:
        fail(f"{label}: stderr {se.strip()!r} does not mention {stderr_has!r}")
    check_png(os.path.join(out, "series.png"), width=9 * DPI, min_height=3 * DPI)
    if two_d:
        check_png(os.path.join(out, "band.png"), width=9 * DPI, min_height=3 * DPI)
    elif os.path.exists(os.path.join(out, "band.png")):
        fail(f"{label}: band.png written for a 1D scene")
    n = n_selected(nt, every)
    frames = sorted(p for p in os.listdir(os.path.join(out, "frames")) if p.endswith(".png"))
    want = [f"frame_{k:04d}.png" for k in range(n)]
    if frames != want:
        fail(f"{label}: frames {frames[:3]}...{frames[-1:]} ({len(frames)}), expected {n}")
    for k in (0, n - 1):
        a = check_png(os.path.join(out, "frames", f"frame_{k:04d}.png"), *FRAME_PX)
        if a is not None and two_d and k == n - 1:
            if colour_fraction(a, "red") < 0.008 or colour_fraction(a, "blue") < 0.008:
                fail(f"{label}: last frame shows no omega/omega0 map (red {colour_fraction(a, 'red'):.3f}, "
                     f"blue {colour_fraction(a, 'blue'):.3f})")
    gif = os.path.join(out, "frames.gif")
    if not os.path.isfile(gif):
        fail(f"{label}: {gif} missing")
    else:
        try:
            with Image.open(gif) as im:
                if im.format != "GIF":
                    fail(f"{gif}: format {im.format}")
                if im.n_frames != n:
                    fail(f"{gif}: {im.n_frames} frames, expected {n}")
                if im.size != FRAME_PX:
                    fail(f"{gif}: size {im.size}, expected {FRAME_PX}")
        except Exception as e:
            fail(f"{gif}: not a valid GIF ({e})")
    print(f"ok {label}: {n} frames", flush=True)


def check_error(label, args, needle):
    rc, so, se = plot(*args)
    if rc != 2:
        fail(f"{label}: exit {rc}, expected 2 (stderr: {se.strip()})")
    elif needle not in se or not se.startswith("plot_series: "):
        fail(f"{label}: message {se.strip()!r} does not say {needle!r}")
    else:
        print(f"ok {label}: {se.strip()}", flush=True)


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    ngf, work = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    t_start = time.time()
    runs = os.path.join(work, "runs")
    plots = os.path.join(work, "plots")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(runs)
    tr = '"transient"'
    ann = ngf_run(ngf, "annular.toml", os.path.join(runs, "ann"), f"case.mode={tr}",
                  "grid.n=60", "solver.t_end=20", "solver.n_out=12")
    sb = ngf_run(ngf, "split_bottom.toml", os.path.join(runs, "sb"),
                 'case.mode="transient-to-steady"', "grid.nr=20", "grid.nz=10", "solver.n_out=12")
    steady = ngf_run(ngf, "split_bottom.toml", os.path.join(runs, "steady"), "grid.nr=20",
                     "grid.nz=10")
    nosnap = ngf_run(ngf, "annular.toml", os.path.join(runs, "nosnap"), f"case.mode={tr}",
                     "grid.n=30", "solver.t_end=5", "solver.n_out=5", "output.snapshots=false")
    with h5py.File(os.path.join(ann, "annular.h5"), "r") as f:
        nt_ann = f["series/time"].shape[0]
    with h5py.File(os.path.join(sb, "split_bottom.h5"), "r") as f:
        nt_sb = f["series/time"].shape[0]
    print(f"runs done ({time.time() - t_start:.1f} s): annulus {nt_ann}, split-bottom {nt_sb} "
          "entries", flush=True)

    # protocol-shaped copies: a stepped annulus (hold, step up, step down until steady) and a
    # split-bottom cell held, then ramped
    pann = os.path.join(runs, "ann_protocol")
    nt_pann = make_protocol(ann, pann, [("hold", nt_ann, 0.01, 0.01, "duration"),
                                        ("step up", nt_ann, 0.03, 0.03, "duration"),
                                        ("step down", nt_ann - 2, 0.005, 0.005, "steady")],
                            "drive_inner_speed", "rad/s", "rad")
    psb = os.path.join(runs, "sb_protocol")
    nt_psb = make_protocol(sb, psb, [("hold", nt_sb - 4, 0.02, 0.02, "duration"),
                                     ("ramp", nt_sb, 0.02, 0.05, "steady")],
                           "drive_omega0", "rad/s", "rad", dome=True)

    # a real transient has /series/wall_travel: --x travel draws against it
    check_plots("annulus", ann, os.path.join(plots, "ann"), nt_ann, 6, False, ("--x", "travel"))
    check_plots("split-bottom", sb, os.path.join(plots, "sb"), nt_sb, 4, True, ("--log-time",))
    # protocol copies: per-stage log time; linear wall travel with the stage boundaries
    check_plots("annulus protocol", pann, os.path.join(plots, "ann_protocol"), nt_pann, 12, False,
                ("--log-time",))
    check_plots("split-bottom protocol", os.path.join(psb, "split_bottom.h5"),
                os.path.join(plots, "sb_protocol"), nt_psb, 6, True, ("--x", "travel"))

    check_error("steady result", [steady, "--out", os.path.join(plots, "steady")], "steady result")
    check_error("missing path", [os.path.join(runs, "nothing_here"), "--out",
                                 os.path.join(plots, "x")], "no such file")
    errdir = os.path.join(runs, "failed")
    os.makedirs(errdir)
    with open(os.path.join(errdir, "error.json"), "w") as fh:
        json.dump({"case": "x", "error": "solver", "message": "IDA failed", "run_id": "0"}, fh)
    check_error("error record", [errdir, "--out", os.path.join(plots, "x")], "IDA failed")
    check_error("no snapshots", [nosnap, "--frames", "--out", os.path.join(plots, "nosnap")],
                "no snapshots")
    check_error("bad --every", [ann, "--frames", "--every", "0", "--out", os.path.join(plots, "x")],
                "--every")
    if os.path.exists(os.path.join(plots, "steady")) or os.path.exists(os.path.join(plots, "x")):
        fail("a failed call created its output directory")

    print(f"{len(failures)} failure(s), {time.time() - t_start:.1f} s")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
