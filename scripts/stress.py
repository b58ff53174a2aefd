#!/usr/bin/python3
"""Numerical stress suite for ngf (issue 5).

Part 1: runs at parameter extremes (planar_shear, annular, chute, split_bottom; dynamic and
reduced form; steady, transient-to-steady, transient), each checked for a verified result
(exit 0) or a clean refusal (exit 2 input error, exit 3 solver error).
Every k-th verified 1D steady solve (--xcheck-every, default 3) is checked independently: the
same case integrated in time by IDA (transient-to-steady from the estimate, polished) must reach
the same state (max g to 1e-6, probes w/w_wall to 1e-6 and ln g to 1e-5); a difference is a
failure (a "converged" that is not the long-time limit).
Part 2: case-file fuzzing (mutated shipped case files through `ngf describe` and `ngf run`):
only exit 0 with a verified result or exit 2 with a message is acceptable.
Part 3 (issue 10, --issue10 SECTIONS; all of them in the full suite, none in --smoke unless
given): one section per defect class, beyond the cases the issue names:
  grids      strongly stretched grids in every scene (grid.beta with cluster low/high/both at the
             refusal limit found by bisection with `ngf describe`, and 0.9 of it; split_bottom
             r_beta, z_beta, r_wall_beta at theirs): the direct steady solve and the
             transient-to-steady route must both verify and agree to 1e-8 in every shared scalar
             (wall stress ratio, wall shear stress, torque, flow rate, max g, band fit, probes:
             w/w_wall relative to 1, g relative to max g);
  txn        two concurrent runs into one directory (both exit 0, or one exit 2 saying "in use"),
             kill -9 of a run over an earlier result: the directory holds one complete result
             (summary.json, HDF5 and resolved case of the same run), and a rerun succeeds;
  inputs     every numeric key of every scene at nan and inf, and every solver key also at -1,
             in every mode (solver keys) or a rotating mode: exit 2 naming the key, "finite" for
             inf; n_out = 1e9; case names (long, '/', '..'); case paths that are a directory, a
             FIFO, /dev/null, /proc/self/mem, /dev/zero: exit 2 naming the path within 10 s;
  onset      chutes at H/H_stop - 1 = 1e-5 ... 1e-2 (and -1e-3) for two materials and two
             angles, stress/torque-driven planar, planar with gravity and annular at
             mu_s (1 + delta), delta in -1e-2 ... 1e-2 and 0, steady and transient-to-steady:
             exit 0 flowing and converged (or arrested, in a transient mode), or exit 3 saying
             onset / no flowing state, never "stalled";
  transient  chute and planar_shear_gravity transients (several starts, angles, grids, output
             times): at every written time the written w must be the momentum solution for the
             written g (recomputed here from the HDF5 snapshot with ngf's harmonic face averages;
             h5py needed), to 1e-8 of max |w|, and the wall shear stress series its flux (the
             recomputation is first checked on steady states); the chute's surface speed must
             converge at second order (observed order in [1.8, 2.6] over n = 100 ... 800);
  parse      31000-part dotted keys and headers, 100000-level nested arrays and inline tables,
             grid.nr = 4294967300, nr x nz beyond int64, grid.n = 2^63 - 1, n_out = 1e9, a
             series of 10000 values, describe at grid.n = 1e6, newlines in --set values,
             `ngf run --set k=v CASE`: a clean exit (2 naming the key, or 0), no crash or hang.
Any other exit (a crash, a timeout, exit 1, a sanitizer's exit 99 under
scripts/test_sanitized.sh) fails, and so does a sanitizer report on stderr whatever the exit
code; the failure listing shows that stderr (the sanitizer report in full).

Prints the counts (verified, refused with reason, solver errors with reason, failures), the
verified steady states closest to their residual tolerance, the slowest runs and every failure
with its command line; writes every run to OUT/stress.csv.

Standard library only (the transient section of part 3 reads HDF5 with h5py when it is there).
Exit status 1 if any failure, else 0.

    scripts/stress.py [--count 240] [--fuzz 60] [--seed 12345] [--ngf build/ngf]
                      [--out /tmp/ngf-stress] [--timeout 60] [--smoke] [--issue10 all|none|SECTIONS]
                      [--jobs NPROC]
"""

import argparse
import csv
import glob
import json
import math
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = os.path.join(REPO, "cases")

SCENE_CASE = {
    "planar_shear": "planar_shear.toml",
    "planar_shear_gravity": "planar_shear_gravity.toml",
    "annular": "annular.toml",
    "chute": "chute.toml",
    "split_bottom": "split_bottom.toml",
}
CASE_NAME = {k: os.path.splitext(v)[0] for k, v in SCENE_CASE.items()}

STATES = {"steady", "transient", "arrested"}
NULL_OK = ("band_fit", "dome")  # JSON null allowed only under these summary entries


# ----------------------------------------------------------------------------- sampling
def toml(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"%s"' % v
    if isinstance(v, int):
        return str(v)
    return repr(float(v))


def logu(rng, lo, hi):
    return math.exp(rng.uniform(math.log(lo), math.log(hi)))


def extreme(rng, lo, hi, log=True, integer=False):
    """An endpoint (60 %) or a (log-)uniform value inside the range."""
    r = rng.random()
    if r < 0.3:
        v = lo
    elif r < 0.6:
        v = hi
    else:
        v = logu(rng, lo, hi) if log else rng.uniform(lo, hi)
    if integer:
        return int(round(v))
    return float("%.6g" % v)


def gen_run(rng, idx, force=None):
    """One run: (variant, dict of overrides key -> python value, tag)."""
    variant = rng.choices(
        ["planar_shear", "planar_shear_gravity", "annular", "chute", "split_bottom"],
        weights=[18, 12, 25, 20, 25])[0]
    scene = "planar_shear" if variant.startswith("planar") else variant
    o = {}
    # mode / form
    mode = rng.choices(["steady", "transient-to-steady", "transient"], weights=[50, 35, 15])[0]
    o["case.mode"] = mode
    if mode == "steady" and rng.random() < 0.35:
        o["case.form"] = "reduced"
    else:
        o["case.form"] = "dynamic"
    two_d = scene == "split_bottom"
    # material: each key at an extreme with probability 1/2
    ranges = [("material.mu_s", 0.05, 0.6, False), ("material.A", 0.05, 2.0, True),
              ("material.b", 0.1, 2.0, True), ("material.alpha", 0.2, 1.0, False),
              ("material.t0", 1e-6, 1e3, True)]
    if scene != "annular" and not (scene == "planar_shear" and variant == "planar_shear"):
        ranges.append(("material.drho", 1e-3, 2500.0, True))
    for key, lo, hi, lg in ranges:
        if rng.random() < 0.5:
            o[key] = extreme(rng, lo, hi, lg)
    # pressure
    if rng.random() < 0.5:
        if rng.random() < 0.25:
            o["pressure.P_top"] = 0.0
        else:
            o["pressure.P_top"] = extreme(rng, 1e-3, 1e4, True)
    # drive
    speed_key = {"planar_shear": "drive.wall_speed", "annular": "drive.inner_speed",
                 "split_bottom": "drive.omega0"}.get(scene)
    if speed_key and rng.random() < 0.6:
        o[speed_key] = extreme(rng, 1e-8, 10.0, True)
    # grid
    transient = mode != "steady"
    if two_d:
        if rng.random() < 0.7:
            nz = extreme(rng, 10, 20 if transient else 30, True, integer=True)
            o["grid.nz"] = nz
            o["grid.nr"] = 2 * nz
        else:
            o["grid.nr"], o["grid.nz"] = (20, 10) if transient else (40, 20)
        if rng.random() < 0.4:
            o["grid.r_beta"] = extreme(rng, 0.0, 12.0, False)
        if rng.random() < 0.4:
            o["grid.z_beta"] = extreme(rng, 0.0, 8.0, False)
    else:
        o["grid.n"] = extreme(rng, 4, 200 if transient else 800, True, integer=True)
        if rng.random() < 0.4:
            o["grid.cluster"] = rng.choice(["low", "high", "both"])
            o["grid.beta"] = extreme(rng, 1.0, 20.0, False)
    # initial state far from steady
    if rng.random() < 0.4:
        o["initial.kind"] = "uniform"
        o["initial.g"] = extreme(rng, 1e-12, 1e3, True)
    tag = ""
    if force == "A0":
        o["material.A"] = 0.0
        tag = "expect-input:A=0"
    elif force == "P0":
        variant = rng.choice(["planar_shear", "annular"])
        scene = variant
        o = {k: v for k, v in o.items()
             if not k.startswith(("grid.", "drive.", "material.drho"))}
        o["grid.n"] = 50
        o["pressure.P_top"] = 0.0
        tag = "expect-input:P_top=0,no gravity"
    return variant, o, tag


def gen_runs(count, seed, smoke):
    rng = random.Random(seed)
    runs = []
    if smoke:
        # deterministic coverage: every scene x mode, both forms, refusals, extremes
        fixed = [
            ("planar_shear", {"case.mode": "steady", "grid.n": 40}, ""),
            ("planar_shear", {"case.mode": "steady", "case.form": "reduced", "grid.n": 40}, ""),
            ("planar_shear", {"case.mode": "transient-to-steady", "grid.n": 30,
                              "initial.kind": "uniform", "initial.g": 1e-12}, ""),
            ("planar_shear_gravity", {"case.mode": "steady", "grid.n": 800,
                                      "grid.cluster": "both", "grid.beta": 20.0}, ""),
            ("planar_shear_gravity", {"case.mode": "transient", "grid.n": 20,
                                      "material.t0": 1e-6}, ""),
            ("annular", {"case.mode": "steady", "grid.n": 4}, ""),
            ("annular", {"case.mode": "steady", "case.form": "reduced", "grid.n": 60,
                         "drive.inner_speed": 10.0}, ""),
            ("annular", {"case.mode": "transient-to-steady", "grid.n": 40,
                         "drive.inner_speed": 1e-8, "material.t0": 1e3}, ""),
            ("annular", {"case.mode": "steady", "grid.n": 50, "material.A": 0.0},
             "expect-input:A=0"),
            ("annular", {"case.mode": "steady", "grid.n": 50, "pressure.P_top": 0.0},
             "expect-input:P_top=0,no gravity"),
            ("planar_shear", {"case.mode": "steady", "grid.n": 50, "pressure.P_top": 0.0},
             "expect-input:P_top=0,no gravity"),
            ("chute", {"case.mode": "steady", "grid.n": 60}, ""),
            ("chute", {"case.mode": "steady", "grid.n": 60, "material.mu_s": 0.6}, ""),
            ("chute", {"case.mode": "transient-to-steady", "grid.n": 40,
                       "material.drho": 2500.0, "pressure.P_top": 1e4}, ""),
            ("chute", {"case.mode": "steady", "case.form": "reduced", "grid.n": 40,
                       "material.A": 2.0, "material.alpha": 1.0}, ""),
            ("split_bottom", {"case.mode": "steady", "grid.nr": 20, "grid.nz": 10}, ""),
            ("split_bottom", {"case.mode": "steady", "case.form": "reduced",
                              "grid.nr": 30, "grid.nz": 15}, ""),
            ("split_bottom", {"case.mode": "transient-to-steady", "grid.nr": 20,
                              "grid.nz": 10}, ""),
            ("split_bottom", {"case.mode": "steady", "grid.nr": 40, "grid.nz": 20,
                              "pressure.P_top": 1e4, "drive.omega0": 10.0}, ""),
            ("split_bottom", {"case.mode": "steady", "grid.nr": 20, "grid.nz": 10,
                              "material.A": 0.0}, "expect-input:A=0"),
        ]
        for v, o, t in fixed:
            o.setdefault("case.form", "dynamic")
            runs.append((v, o, t))
        while len(runs) < count:
            v, o, t = gen_run(rng, len(runs))
            if "grid.n" in o:
                o["grid.n"] = min(o["grid.n"], 100)
            if "grid.nr" in o:
                o["grid.nr"], o["grid.nz"] = 20, 10
            runs.append((v, o, t))
        return runs[:count]
    for i in range(count):
        force = None
        if i % 60 == 7:
            force = "A0"
        elif i % 60 == 37:
            force = "P0"
        runs.append(gen_run(rng, i, force))
    return runs


# ----------------------------------------------------------------------------- checks
def nonfinite_paths(x, path=""):
    """Paths of non-finite numbers, and of nulls outside band_fit / dome entries."""
    bad = []
    if isinstance(x, dict):
        for k, v in x.items():
            bad += nonfinite_paths(v, path + "/" + str(k))
    elif isinstance(x, list):
        for i, v in enumerate(x):
            bad += nonfinite_paths(v, "%s[%d]" % (path, i))
    elif x is None:
        if not any(s in path for s in NULL_OK):
            bad.append(path + " = null")
    elif isinstance(x, bool):
        pass
    elif isinstance(x, (int, float)):
        if not math.isfinite(x):
            bad.append("%s = %r" % (path, x))
    return bad


def _const(name):
    return float(name)  # NaN, Infinity, -Infinity: flagged as non-finite by the walk


def verify_success(outdir, mode=None, form=None):
    """Problems with a run that exited 0 (empty list: verified). Returns (problems, summary)."""
    probs = []
    sp = os.path.join(outdir, "summary.json")
    if not os.path.isfile(sp):
        return ["exit 0 but no summary.json"], None
    try:
        with open(sp, "rb") as f:
            s = json.loads(f.read().decode("utf-8"), parse_constant=_const)
    except Exception as e:  # noqa: BLE001
        return ["summary.json does not parse: %s" % e], None
    if not isinstance(s, dict):
        return ["summary.json is not an object"], None
    if s.get("stale_marker"):
        return ["summary.json is the stale one placed before the run"], None
    probs += ["non-finite/null in summary: " + p for p in nonfinite_paths(s)]
    state = s.get("state")
    if state not in STATES:
        probs.append("state = %r not in %s" % (state, sorted(STATES)))
    conv = s.get("converged")
    res, tol = s.get("residual_max_norm"), s.get("residual_tolerance")
    numok = isinstance(res, (int, float)) and isinstance(tol, (int, float))
    if state == "steady":
        if conv is not True:
            probs.append("state steady but converged = %r" % conv)
        if not numok:
            probs.append("state steady but residual_max_norm/residual_tolerance missing")
        elif not res <= tol:
            probs.append("state steady but residual_max_norm %.3g > residual_tolerance %.3g"
                         % (res, tol))
    if conv is True and numok and not res <= tol:
        if state != "steady":
            probs.append("converged = true but residual_max_norm %.3g > tolerance %.3g"
                         % (res, tol))
    if state == "arrested":
        if conv is True:
            probs.append("state arrested but converged = true")
        if s.get("flowing") is True:
            probs.append("state arrested but flowing = true")
    if mode is not None and s.get("mode") not in (None, mode):
        probs.append("summary mode %r, asked %r" % (s.get("mode"), mode))
    if form is not None and s.get("form") not in (None, form):
        probs.append("summary form %r, asked %r" % (s.get("form"), form))
    if mode == "steady" and state not in (None, "steady"):
        probs.append("steady mode returned state %r (a steady solve must converge or fail)"
                     % state)
    name = s.get("case")
    h5 = os.path.join(outdir, "%s.h5" % name) if isinstance(name, str) else None
    if not h5 or not os.path.isfile(h5):
        probs.append("no %s.h5 next to summary.json" % name)
    elif os.path.getsize(h5) < 8 or open(h5, "rb").read(8) != b"\x89HDF\r\n\x1a\n":
        probs.append("%s.h5 is not an HDF5 file" % name)
    if isinstance(name, str) and not os.path.isfile(
            os.path.join(outdir, "%s.resolved.toml" % name)):
        probs.append("no %s.resolved.toml" % name)
    return probs, s


def verify_failure(outdir, rc, stderr):
    """Problems with a run that exited 2 or 3. Returns (problems, message)."""
    probs = []
    word = "input error" if rc == 2 else "solver error"
    kind = "input" if rc == 2 else "solver"
    if os.path.exists(os.path.join(outdir, "summary.json")):
        probs.append("exit %d but summary.json left in the output dir" % rc)
    left = sorted(os.path.basename(p) for p in glob.glob(os.path.join(outdir, "*.h5"))
                  + glob.glob(os.path.join(outdir, "*.xdmf")))
    if left:
        probs.append("exit %d but left %s" % (rc, ", ".join(left)))
    msg = ""
    ep = os.path.join(outdir, "error.json")
    if not os.path.isfile(ep):
        probs.append("exit %d but no error.json" % rc)
    else:
        try:
            with open(ep, "rb") as f:
                e = json.loads(f.read().decode("utf-8"))
            msg = e.get("message") or ""
            if not msg:
                probs.append("error.json has no message")
            if e.get("error") not in (None, kind):
                probs.append("error.json error = %r, exit %d" % (e.get("error"), rc))
        except Exception as ex:  # noqa: BLE001
            probs.append("error.json does not parse: %s" % ex)
    if word not in stderr:
        probs.append("exit %d but stderr does not say %r" % (rc, word))
    if not msg:
        for line in stderr.splitlines():
            if word in line:
                msg = line.split(word + ":", 1)[-1].strip()
                break
    return probs, msg


def prefix(msg):
    """Message prefix for counting: up to the first ':' (else 60 chars), digits folded."""
    msg = re.sub(r"^case file [^:\s]+:", "case file:", msg)
    msg = re.sub(r"'[^']*'", "'...'", msg)
    seg = msg.split(":")
    p = seg[0] if ":" in msg[:90] else msg[:60]
    if seg[0].strip() in ("case", "case file") and len(seg) > 1:
        p = seg[0] + ":" + seg[1].split(" at line")[0].split(" (")[0]
    out, prev = [], ""
    for ch in p.strip():
        c = "#" if ch.isdigit() else ch
        if c == "#" and prev == "#":
            continue
        out.append(c)
        prev = c
    return "".join(out)


def run_cmd(cmd, timeout):
    t = time.monotonic()
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           timeout=timeout)
        rc, err = p.returncode, p.stderr.decode("utf-8", "replace")
    except subprocess.TimeoutExpired as e:
        rc, err = "timeout", (e.stderr or b"").decode("utf-8", "replace")
    return rc, err, time.monotonic() - t


# A sanitized ngf (scripts/test_sanitized.sh: ASan + UBSan, exit code 99) reports on stderr.
SANITIZER_MARKERS = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", ": runtime error: ")


def sanitizer_report(err):
    """The sanitizer report in a run's stderr (list of lines, at most 80), or []."""
    lines = err.splitlines()
    for i, l in enumerate(lines):
        if any(m in l for m in SANITIZER_MARKERS):
            if i > 0 and lines[i - 1].startswith("====="):
                i -= 1
            return lines[i:i + 80]
    return []


def abnormal(rc, err, timeout, first, bad_exit):
    """(problems, stderr lines to show) for a run whose exit is neither a result nor a clean
    refusal (bad_exit: the problem for an unexpected exit code), or whose stderr holds a
    sanitizer report whatever its exit code (then the report is shown in full)."""
    report = sanitizer_report(err)
    probs = []
    if rc == "timeout":
        probs.append("timeout after %g s" % timeout)
    elif rc < 0:
        probs.append("killed by signal %d (crash)" % -rc)
    elif bad_exit:
        probs.append(bad_exit)
    if report:
        summary = [l for l in report if l.startswith("SUMMARY:")]
        probs.append("sanitizer: " + (summary[0] if summary else report[0]).strip())
        return probs, report
    if first:
        probs.append("stderr: " + first)
    return probs, err.rstrip().splitlines()[-20:]


def shq(a):
    if a and all(c.isalnum() or c in "-_./=:+,@%" for c in a):
        return a
    return "'" + a.replace("'", "'\\''") + "'"


def cross_check(args, case, o, outdir, stats, i, line):
    """An independent check of a verified steady solve: the same case integrated in time by IDA
    (transient-to-steady from the scene's estimate, polished) must reach the same state. Both
    verified and flowing but different: the steady solve reported a state that is not the
    long-time limit (failure). The transient not reaching a verified state: a note."""
    with open(os.path.join(outdir, "summary.json")) as f:
        a = json.load(f)
    xdir = outdir + "_xcheck"
    shutil.rmtree(xdir, ignore_errors=True)
    os.makedirs(xdir)
    xo = dict(o, **{"case.mode": "transient-to-steady", "initial.kind": "estimate", "output.snapshots": False})
    xcmd = [args.ngf, "run", case] + sum((["--set", "%s=%s" % (k, toml(v))] for k, v in xo.items()), []) + ["--out", xdir]
    xrc, xerr, _ = run_cmd(xcmd, args.timeout)
    stats["xcheck"]["run"] = stats["xcheck"].get("run", 0) + 1
    xp, b = verify_success(xdir, "transient-to-steady") if xrc == 0 else (["exit %s" % xrc], None)
    if xp or (b or {}).get("state") != "steady":
        stats["xcheck"]["transient did not reach a verified steady state"] = \
            stats["xcheck"].get("transient did not reach a verified steady state", 0) + 1
        stats["notes"].append("run %04d: cross-check not possible, transient-to-steady: %s" %
                              (i, "; ".join(xp) or (b or {}).get("state")))
        shutil.rmtree(xdir, ignore_errors=True)
        return []
    probs = []

    def rel(x, y):
        return abs(x - y) / max(abs(x), abs(y), 1e-300)
    if rel(a["max_g_per_s"], b["max_g_per_s"]) > 1e-6:
        probs.append("steady solve and IDA's long-time limit differ: max g %.9g vs %.9g 1/s"
                     % (a["max_g_per_s"], b["max_g_per_s"]))
    for pa, pb in zip(a.get("probes", []), b.get("probes", [])):
        dw = abs(pa["w_norm"] - pb["w_norm"])
        dlg = abs(math.log(pa["g_per_s"]) - math.log(pb["g_per_s"])) if pa["g_per_s"] > 0 and pb["g_per_s"] > 0 else 0.0
        if dw > 1e-6 or dlg > 1e-5:
            probs.append("steady solve and IDA's long-time limit differ at a probe: w/w_wall %.9g vs %.9g, "
                         "g %.6g vs %.6g 1/s" % (pa["w_norm"], pb["w_norm"], pa["g_per_s"], pb["g_per_s"]))
            break
    key = "agree" if not probs else "DISAGREE"
    stats["xcheck"][key] = stats["xcheck"].get(key, 0) + 1
    shutil.rmtree(xdir, ignore_errors=True)
    return probs


# ----------------------------------------------------------------------------- part 1
def stress_runs(args, runs, rows, fails, stats):
    for i, (variant, o, tag) in enumerate(runs):
        case = os.path.join(CASES, SCENE_CASE[variant])
        outdir = os.path.join(args.out, "runs", "%04d" % i)
        shutil.rmtree(outdir, ignore_errors=True)
        os.makedirs(outdir)
        stale = i % 2 == 0  # results of an "earlier run" that a failed run must remove
        if stale:
            name = CASE_NAME[variant]
            with open(os.path.join(outdir, "summary.json"), "w") as f:
                f.write('{"stale_marker": true}\n')
            with open(os.path.join(outdir, name + ".h5"), "wb") as f:
                f.write(b"stale")
        cmd = [args.ngf, "run", case]
        for k, v in o.items():
            cmd += ["--set", "%s=%s" % (k, toml(v))]
        cmd += ["--out", outdir]
        rc, err, dt = run_cmd(cmd, args.timeout)
        first = err.strip().splitlines()[0] if err.strip() else ""
        probs, state, cat, detail = [], "", "", []
        resid = ""
        if rc == 0:
            probs, s = verify_success(outdir, o.get("case.mode"), o.get("case.form"))
            state = (s or {}).get("state", "")
            try:
                if state == "steady":
                    resid = "%.3g" % (s["residual_max_norm"] / s["residual_tolerance"])
            except (KeyError, TypeError, ZeroDivisionError):
                pass
            cat = "steady" if state == "steady" else state
            if tag.startswith("expect-input"):
                probs.append("expected an input error (%s), got exit 0" % tag[13:])
        elif rc in (2, 3):
            probs, msg = verify_failure(outdir, rc, err)
            cat = "input" if rc == 2 else "solver"
            stats[cat][prefix(msg)] = stats[cat].get(prefix(msg), 0) + 1
            if tag.startswith("expect-input") and rc != 2:
                probs.append("expected an input error (%s), got exit %d" % (tag[13:], rc))
        else:
            cat = "failure"
            probs, detail = abnormal(rc, err, args.timeout, first, "unexpected exit code %s" % rc)
        if cat != "failure" and sanitizer_report(err):
            cat = "failure"
            more, detail = abnormal(rc, err, args.timeout, first, None)
            probs += more
        line = " ".join(shq(c) for c in cmd)
        if rc == 3 and o.get("case.mode") == "steady" and "no flowing steady state" in err:
            # cross-check the diagnosis: does IDA from the same start reach a flowing state?
            xdir = outdir + "_x"
            shutil.rmtree(xdir, ignore_errors=True)
            os.makedirs(xdir)
            xo = dict(o, **{"case.mode": "transient-to-steady", "case.form": "dynamic"})
            xcmd = [args.ngf, "run", case] + sum(
                (["--set", "%s=%s" % (k, toml(v))] for k, v in xo.items()), []) + ["--out", xdir]
            xrc, xerr, xdt = run_cmd(xcmd, args.timeout)
            if xrc == 0:
                xp, xs = verify_success(xdir, "transient-to-steady")
                if not xp and (xs or {}).get("state") == "steady" and xs.get("flowing") is True:
                    stats["notes"].append(
                        "run %04d: steady solve says 'no flowing steady state' but "
                        "transient-to-steady from the same start reaches a verified flowing "
                        "steady state (max g %.3g 1/s): %s" % (i, xs.get("max_g_per_s", 0), line))
        if (not probs and rc == 0 and state == "steady" and o.get("case.mode", "steady") == "steady"
                and o.get("case.form", "dynamic") == "dynamic" and variant != "split_bottom"
                and args.xcheck_every > 0 and i % args.xcheck_every == 0):
            probs += cross_check(args, case, o, outdir, stats, i, line)
        if probs:
            fails.append(("run %04d" % i, line, probs, detail))
            if stale and any("stale" in p for p in probs):
                probs.append("(output dir held stale %s.h5/summary.json before the run)"
                             % CASE_NAME[variant])
        stats["count"][cat] = stats["count"].get(cat, 0) + 1
        rows.append({"part": "run", "id": "%04d" % i, "case": SCENE_CASE[variant],
                     "overrides": " ".join("%s=%s" % (k, toml(v)) for k, v in o.items()),
                     "exit": rc, "state": state, "time_s": "%.3f" % dt,
                     "stderr_first_line": first, "ok": not probs,
                     "problems": "; ".join(probs), "command": line,
                     "residual_over_tolerance": resid})
        if args.verbose:
            print("%04d rc=%s %-10s %6.2fs %s %s" % (i, rc, state, dt, variant,
                                                   "FAIL " + "; ".join(probs) if probs else ""),
                  flush=True)


# ----------------------------------------------------------------------------- part 2
MUTATIONS = ["truncate", "delete_line", "duplicate_line", "garbage_value", "unknown_key",
             "flip_quote", "invalid_utf8"]
GARBAGE = ["@@", "1e999", "nan", "-inf", "[1, 2", "{", "\"unterminated", "0x", "true",
           "1.2.3", "''", "\"\"", "-1", "1e-400", "[[]]", "\\u0000", "= =", "9" * 30]


def mutate(rng, data, kind):
    lines = data.split(b"\n")
    if kind == "truncate":
        return data[:rng.randrange(len(data))]
    if kind == "delete_line":
        del lines[rng.randrange(len(lines))]
    elif kind == "duplicate_line":
        i = rng.randrange(len(lines))
        lines.insert(rng.randrange(len(lines) + 1), lines[i])
    elif kind == "garbage_value":
        cand = [i for i, l in enumerate(lines) if b"=" in l and not l.lstrip().startswith(b"#")]
        i = rng.choice(cand)
        k = lines[i].split(b"=", 1)[0]
        lines[i] = k + b"= " + rng.choice(GARBAGE).encode()
    elif kind == "unknown_key":
        i = rng.randrange(len(lines) + 1)
        lines.insert(i, rng.choice([b"bogus_key = 1", b"mu_sx = 0.2", b"[nonsense]",
                                    b"grid.n = 10", b"case = 3"]))
    elif kind == "flip_quote":
        cand = [i for i, l in enumerate(lines) if b'"' in l or b"'" in l]
        i = rng.choice(cand)
        l = bytearray(lines[i])
        pos = [j for j, c in enumerate(l) if c in (0x22, 0x27)]
        j = rng.choice(pos)
        l[j] = 0x27 if l[j] == 0x22 else 0x22
        lines[i] = bytes(l)
    elif kind == "invalid_utf8":
        pos = rng.randrange(len(data) + 1)
        return data[:pos] + rng.choice([b"\xff", b"\xc3\x28", b"\xed\xa0\x80", b"\xf8\x88"]) \
            + data[pos:]
    return b"\n".join(lines)


def fuzz(args, n, seed, rows, fails, stats):
    rng = random.Random(seed + 1)
    files = sorted(glob.glob(os.path.join(CASES, "*.toml")))
    fdir = os.path.join(args.out, "fuzz")
    shutil.rmtree(fdir, ignore_errors=True)
    os.makedirs(fdir)
    for i in range(n):
        src = files[i % len(files)] if i < len(files) else rng.choice(files)
        kind = MUTATIONS[i % len(MUTATIONS)] if i < 2 * len(MUTATIONS) else rng.choice(MUTATIONS)
        with open(src, "rb") as f:
            data = f.read()
        mdata = mutate(rng, data, kind)
        path = os.path.join(fdir, "%03d_%s_%s" % (i, kind, os.path.basename(src)))
        with open(path, "wb") as f:
            f.write(mdata)
        two_d = b'scene = "split_bottom"' in data
        small = ["--set", "grid.nr=20", "--set", "grid.nz=10"] if two_d else \
            ["--set", "grid.n=40"]
        if re.search(rb'(?m)^key = "[^"]+"', data):
            small += ["--set", 'series.key=""', "--set", "series.values=[]"]  # one core only
        for sub in ("describe", "run"):
            outdir = os.path.join(fdir, "%03d_out" % i)
            cmd = [args.ngf, sub, path] + small
            if sub == "run":
                shutil.rmtree(outdir, ignore_errors=True)
                os.makedirs(outdir)
                cmd += ["--out", outdir]
            rc, err, dt = run_cmd(cmd, args.timeout)
            first = err.strip().splitlines()[0] if err.strip() else ""
            probs, state, detail = [], "", []
            if rc == 0:
                cat = "ok"
                if sub == "run":
                    probs, s = verify_success(outdir)
                    state = (s or {}).get("state", "")
            elif rc == 2:
                cat = "input"
                if sub == "run":
                    probs, msg = verify_failure(outdir, rc, err)
                else:
                    msg = first.split("input error:", 1)[-1].strip()
                    if "input error" not in err:
                        probs.append("exit 2 but stderr does not say 'input error'")
                    if not msg:
                        probs.append("exit 2 without a message")
                stats["fuzz_input"][prefix(msg)] = stats["fuzz_input"].get(prefix(msg), 0) + 1
            else:
                cat = "failure"
                probs, detail = abnormal(
                    rc, err, args.timeout, first,
                    "exit %s (only 0 or 2 are acceptable for a mutated file)" % rc)
            if cat != "failure" and sanitizer_report(err):
                cat = "failure"
                more, detail = abnormal(rc, err, args.timeout, first, None)
                probs += more
            line = " ".join(shq(c) for c in cmd)
            if rc == 0 and kind == "unknown_key" and sub == "run":
                stats["notes"].append("fuzz %03d: %s accepted (exit 0) with an unknown key/section "
                                      "inserted (keys are documented as strict): %s"
                                      % (i, os.path.basename(path), line))
            if probs:
                fails.append(("fuzz %03d %s (%s of %s)" % (i, sub, kind, os.path.basename(src)),
                              line, probs, detail))
            key = "%s %s" % (sub, cat)
            stats["fuzz"][key] = stats["fuzz"].get(key, 0) + 1
            rows.append({"part": "fuzz-" + sub, "id": "%03d" % i, "case": path,
                         "overrides": kind + " " + " ".join(small[1::2]),
                         "exit": rc, "state": state, "time_s": "%.3f" % dt,
                         "stderr_first_line": first, "ok": not probs,
                         "problems": "; ".join(probs), "command": line,
                         "residual_over_tolerance": ""})
            if args.verbose:
                print("fuzz %03d %-8s rc=%s %s %s" % (i, sub, rc, kind,
                                                     "FAIL " + "; ".join(probs) if probs else ""),
                      flush=True)


# ----------------------------------------------------------------------------- part 3: issue 10
# One section per defect class of issue 10, each beyond the cases the issue names (other scenes,
# keys, instants). Every point is a command (or a few) and the rule its outcome must meet; a point
# that breaks its rule is a failure, printed with its command line like those of parts 1 and 2.
SECTIONS = ("grids", "txn", "inputs", "onset", "transient", "parse")
SOLVER_REAL = ("solver.rtol", "solver.atol", "solver.ftol", "solver.t_end", "solver.ss_tol", "solver.mu_eps",
               "solver.arrest_ratio")
SOLVER_INT = ("solver.max_iters", "solver.n_out", "solver.max_steps")
INT_KEYS = ("grid.n", "grid.nr", "grid.nz", "limits.max_cells", "limits.max_outputs", "limits.max_series") + SOLVER_INT
NAN_MEANS_UNSET = ("drive.wall_stress", "drive.inner_torque")
MODES = ("steady", "transient", "transient-to-steady")
AGREE = 1e-8  # steady vs transient-to-steady scalars; written transient w vs momentum for the written g


def run_full(cmd, timeout, cwd=None):
    """(exit code or "timeout", stdout, stderr, seconds)."""
    t = time.monotonic()
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                           timeout=timeout, cwd=cwd)
        rc, out, err = p.returncode, p.stdout, p.stderr
    except subprocess.TimeoutExpired as e:
        rc, out, err = "timeout", e.stdout or b"", e.stderr or b""
    return rc, out.decode("utf-8", "replace"), err.decode("utf-8", "replace"), time.monotonic() - t


def ngf_cmd(args, sub, case, sets, out=None):
    """The command line of `ngf SUB CASE --set ... [--out OUT]` (case: a variant or a path)."""
    path = os.path.join(CASES, SCENE_CASE[case]) if case in SCENE_CASE else case
    cmd = [args.ngf, sub, path] + sum((["--set", s] for s in sets), [])
    return cmd + (["--out", out] if out else [])


def pmap(args, fn, items):
    """fn over items on --jobs workers (ngf runs are independent processes), results in order."""
    import concurrent.futures
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        return list(ex.map(fn, items))


def out_dir(args, section, pid):
    d = os.path.join(args.out, "issue10", section, pid)
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    return d


def basic_problems(rc, err, allowed, timeout):
    """A crash, timeout, sanitizer report or an exit code outside `allowed`."""
    probs = []
    if rc == "timeout":
        probs.append("timeout after %g s" % timeout)
    elif rc < 0:
        probs.append("killed by signal %d (crash)" % -rc)
    elif rc not in allowed:
        probs.append("exit %d (expected %s)" % (rc, " or ".join(str(a) for a in allowed)))
    rep = sanitizer_report(err)
    if rep:
        s = [l for l in rep if l.startswith("SUMMARY:")]
        probs.append("sanitizer: " + (s[0] if s else rep[0]).strip())
    return probs


def error_message(err, rc):
    word = "input error:" if rc == 2 else "solver error:"
    line = next((l for l in err.splitlines() if word in l), "")
    return line.split(word, 1)[-1].strip() if line else ""


class Part3:
    """Rows and failures of part 3, and the count of points per section."""

    def __init__(self, args, rows, fails, stats):
        self.args, self.rows, self.fails, self.stats = args, rows, fails, stats
        stats.setdefault("issue10", {})

    def record(self, section, pid, cmd, probs, rc="", dt=0.0, err="", state="", note=""):
        line = cmd if isinstance(cmd, str) else " ".join(shq(c) for c in cmd)
        st = self.stats["issue10"].setdefault(section, {"points": 0, "failed": 0})
        st["points"] += 1
        if probs:
            st["failed"] += 1
            self.fails.append(("issue10 %s %s" % (section, pid), line, probs,
                               sanitizer_report(err) or err.rstrip().splitlines()[-6:]))
        first = err.strip().splitlines()[0] if err.strip() else ""
        self.rows.append({"part": "issue10-" + section, "id": pid, "case": "", "overrides": note,
                          "exit": rc, "state": state, "time_s": "%.3f" % dt, "stderr_first_line": first,
                          "ok": not probs, "problems": "; ".join(probs), "command": line,
                          "residual_over_tolerance": ""})
        if self.args.verbose:
            print("issue10 %-9s %-28s rc=%s %s" % (section, pid, rc, "FAIL " + "; ".join(probs) if probs else ""),
                  flush=True)

    def run(self, section, pid, case, sets, sub="run", timeout=None):
        """One ngf run into its own directory: dict with rc, err, out, dt, dir, cmd, summary."""
        d = out_dir(self.args, section, pid)
        cmd = ngf_cmd(self.args, sub, case, sets, d if sub != "describe" else None)
        rc, out, err, dt = run_full(cmd, timeout or self.args.timeout)
        s = None
        if rc == 0 and sub == "run" and os.path.isfile(os.path.join(d, "summary.json")):
            with open(os.path.join(d, "summary.json")) as f:
                s = json.loads(f.read(), parse_constant=float)
        return {"rc": rc, "out": out, "err": err, "dt": dt, "dir": d, "cmd": cmd, "summary": s}


# --- class 1: strongly stretched grids, steady vs transient-to-steady to 1e-8 in every scalar
def refusal_limit(args, case, sets, key, hi):
    """The largest value of `key` in [0, hi] that `ngf describe` accepts (bisection to hi/2^14)."""
    def ok(v):
        rc = run_full(ngf_cmd(args, "describe", case, sets + ["%s=%.9g" % (key, v)]), args.timeout)[0]
        return rc == 0
    if ok(hi):
        return hi
    lo = 0.0
    for _ in range(14):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return float("%.5g" % lo) if ok(float("%.5g" % lo)) else lo


PAIR_SCALARS = ("wall_stress_ratio", "wall_shear_stress_Pa", "torque_per_height_N", "flow_rate_m2_per_s",
                "max_g_per_s", "torque_drive_Nm", "torque_still_Nm")


def scalar_differences(a, b):
    """[(name, a, b, relative difference)] of the result scalars two summaries share. Probes: w/w_wall
    relative to 1, g relative to the max g, mu relative to itself; the rest relative to itself."""
    out = []

    def rel(x, y, scale=None):
        s = scale if scale is not None else max(abs(x), abs(y))
        return abs(x - y) / s if s > 0 else 0.0
    for k in PAIR_SCALARS:
        if isinstance(a.get(k), (int, float)) and isinstance(b.get(k), (int, float)):
            out.append((k, a[k], b[k], rel(a[k], b[k])))
    for k in ("R_c_m", "delta_m"):
        x, y = (a.get("band_fit") or {}).get(k), (b.get("band_fit") or {}).get(k)
        if isinstance(x, float) and isinstance(y, float):
            out.append(("band_fit." + k, x, y, rel(x, y)))
    gmax = max(a.get("max_g_per_s") or 0.0, b.get("max_g_per_s") or 0.0)
    for j, (pa, pb) in enumerate(zip(a.get("probes", []), b.get("probes", []))):
        for k, scale in (("w_norm", 1.0), ("g_per_s", gmax or None), ("mu", None)):
            if isinstance(pa.get(k), (int, float)) and isinstance(pb.get(k), (int, float)):
                out.append(("probes[%d].%s" % (j, k), pa[k], pb[k], rel(pa[k], pb[k], scale)))
    return out


def pair_point(p3, section, pid, case, sets):
    """The direct steady solve and the transient-to-steady route on one grid: both verified steady,
    every shared scalar within AGREE."""
    a = p3.run(section, pid + "_steady", case, sets + ["case.mode=\"steady\""])
    b = p3.run(section, pid + "_t2s", case, sets + ["case.mode=\"transient-to-steady\"", "output.snapshots=false"])
    probs = []
    for tag, r, mode in (("steady", a, "steady"), ("transient-to-steady", b, "transient-to-steady")):
        probs += ["%s: %s" % (tag, p) for p in basic_problems(r["rc"], r["err"], (0,), p3.args.timeout)]
        if r["rc"] == 0:
            vp, s = verify_success(r["dir"], mode)
            probs += ["%s: %s" % (tag, p) for p in vp]
            if s and s.get("state") != "steady":
                probs.append("%s: state %r on an accepted grid" % (tag, s.get("state")))
        elif r["rc"] in (2, 3):
            probs.append("%s: %s" % (tag, error_message(r["err"], r["rc"])[:160]))
    worst = ""
    if a["summary"] and b["summary"] and not probs:
        diffs = scalar_differences(a["summary"], b["summary"])
        bad = [d for d in diffs if not d[3] <= AGREE]
        if not diffs:
            probs.append("no shared scalars to compare")
        for name, x, y, r in bad[:4]:
            probs.append("%s: steady %.12g vs transient-to-steady %.12g (relative %.2g > %g)" % (name, x, y, r, AGREE))
        worst = "max rel diff %.2g" % max(d[3] for d in diffs) if diffs else ""
    p3.record(section, pid, " ".join(shq(c) for c in a["cmd"]) + "   vs case.mode=transient-to-steady", probs,
              "%s/%s" % (a["rc"], b["rc"]), a["dt"] + b["dt"], a["err"] + b["err"], note=" ".join(sets) + " " + worst)


def section_grids(p3):
    args = p3.args
    points = []
    clusters = ("low",) if args.smoke else ("low", "high", "both")
    variants = ("annular", "chute") if args.smoke else ("planar_shear", "planar_shear_gravity", "annular", "chute")
    for variant in variants:
        for cl in clusters:
            base = ["grid.n=%d" % (60 if args.smoke else 100), "grid.cluster=\"%s\"" % cl]
            lim = refusal_limit(args, variant, base, "grid.beta", 20.0)
            for f in ((1.0,) if args.smoke else (1.0, 0.9)):
                points.append(("%s_%s_beta%.4g" % (variant, cl, lim * f), variant, base + ["grid.beta=%.5g" % (lim * f)]))
    if not args.smoke:
        base2 = ["grid.nr=40", "grid.nz=20", "grid.r_beta=0", "grid.z_beta=0", "grid.r_wall_beta=0"]
        for key, hi in (("grid.r_beta", 20.0), ("grid.z_beta", 20.0), ("grid.r_wall_beta", 10.0)):
            sets = [s for s in base2 if not s.startswith(key + "=")]
            lim = refusal_limit(args, "split_bottom", sets, key, hi)
            points.append(("split_bottom_%s%.4g" % (key[5:], lim), "split_bottom", sets + ["%s=%.5g" % (key, lim)]))
        points.append(("split_bottom_all", "split_bottom", ["grid.nr=40", "grid.nz=20", "grid.r_beta=8", "grid.z_beta=6",
                                                            "grid.r_wall_beta=4"]))
    pmap(args, lambda p: pair_point(p3, "grids", p[0], p[1], p[2]), points)


# --- class 2: outputs as a transaction (a few points; the dedicated test is elsewhere)
TXN_SETS = ["case.mode=\"transient\"", "grid.n=1500", "solver.n_out=400"]


def result_set(d, name):
    """What a directory holds: 'none', or the inner speed of a complete, consistent result, or a
    description of a mixed/partial one."""
    files = {f: os.path.isfile(os.path.join(d, f)) for f in ("summary.json", name + ".h5", name + ".resolved.toml")}
    if not any(files.values()):
        return "none", []
    if not all(files.values()):
        return "partial", ["partial result: %s" % ", ".join("%s %s" % (f, "present" if v else "missing")
                                                            for f, v in sorted(files.items()))]
    speeds = {}
    try:
        with open(os.path.join(d, "summary.json")) as f:
            speeds["summary.json"] = json.load(f).get("w_wall")
    except Exception as e:  # noqa: BLE001
        return "broken", ["summary.json unreadable: %s" % e]
    m = re.search(r"(?m)^inner_speed = ([^\s#]+)", open(os.path.join(d, name + ".resolved.toml")).read())
    speeds["resolved.toml"] = float(m.group(1)) if m else None
    try:
        import h5py
        with h5py.File(os.path.join(d, name + ".h5"), "r") as h:
            speeds["h5"] = float(h.attrs["w_wall"])
    except ImportError:
        pass
    except Exception as e:  # noqa: BLE001
        return "broken", ["%s.h5 unreadable: %s" % (name, e)]
    vals = set(speeds.values())
    if len(vals) != 1:
        return "mixed", ["mixed result: inner speed %s" % ", ".join("%s %s" % kv for kv in sorted(speeds.items()))]
    return "%g" % vals.pop(), []


def wait_for(p, timeout):
    """(exit code or "timeout", stderr) of a started process (killed at the timeout)."""
    try:
        _, err = p.communicate(timeout=timeout)
        return p.returncode, err.decode("utf-8", "replace")
    except subprocess.TimeoutExpired:
        p.kill()
        _, err = p.communicate()
        return "timeout", err.decode("utf-8", "replace")


def section_txn(p3):
    args = p3.args
    pairs = 1 if args.smoke else 3
    for k in range(pairs):  # two runs into one directory at once
        d = out_dir(args, "txn", "concurrent%d" % k)
        cmds = [ngf_cmd(args, "run", "annular", TXN_SETS + ["drive.inner_speed=%g" % s], d) for s in (0.01, 0.02)]
        procs = [subprocess.Popen(c, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for c in cmds]
        t = time.monotonic()
        res = [wait_for(p, args.timeout) for p in procs]
        probs = []
        for (rc, err) in res:
            probs += basic_problems(rc, err, (0, 2), args.timeout)
            if rc == 2 and "in use" not in err:
                probs.append("exit 2 without an 'in use' message: %s" % error_message(err, 2)[:120])
        state, more = result_set(d, "annular")
        probs += more
        if state == "none":
            probs.append("no result left by two concurrent runs")
        p3.record("txn", "concurrent%d" % k, " & ".join(" ".join(shq(c) for c in cm) for cm in cmds), probs,
                  "/".join(str(r[0]) for r in res), time.monotonic() - t, res[0][1] + res[1][1], state)
    delays = (0.3,) if args.smoke else (0.05, 0.3, 0.8)
    for delay in delays:  # kill -9 of a run over an earlier complete result
        pid = "kill%.2f" % delay
        d = out_dir(args, "txn", pid)
        first = ngf_cmd(args, "run", "annular", TXN_SETS + ["drive.inner_speed=0.01"], d)
        rc0, _, err0, _ = run_full(first, args.timeout)
        probs = basic_problems(rc0, err0, (0,), args.timeout)
        second = ngf_cmd(args, "run", "annular", TXN_SETS + ["drive.inner_speed=0.02"], d)
        p = subprocess.Popen(second, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(delay)
        p.send_signal(signal.SIGKILL)
        p.wait()
        state, more = result_set(d, "annular")
        probs += more
        if state == "none":
            probs.append("the earlier complete result is gone after kill -9 of a second run")
        rc2, _, err2, _ = run_full(ngf_cmd(args, "run", "annular", TXN_SETS + ["drive.inner_speed=0.03"], d),
                                   args.timeout)  # the directory is usable again
        probs += ["rerun after the kill: %s" % q for q in basic_problems(rc2, err2, (0,), args.timeout)]
        if rc2 == 0:
            st2, more2 = result_set(d, "annular")
            probs += ["rerun after the kill: %s" % q for q in more2]
            if st2 != "0.03":
                probs.append("rerun after the kill left the result of inner speed %s, not 0.03" % st2)
        p3.record("txn", pid, " ".join(shq(c) for c in second) + "  (SIGKILL after %g s)" % delay, probs,
                  "-9", delay, err0 + err2, state)


# --- class 3: every value checked in every mode; names and case files that are not regular
def numeric_keys(args, case):
    """The numeric keys of a scene: those whose resolved value (`ngf describe`) is a number, with
    whether the key is an integer: [(key, is_integer)]."""
    return [(k, k in INT_KEYS) for k in describe_values(args, case, []) if not k.startswith("series.")]


def input_point(p3, pid, case, sets, key, expect_finite):
    r = p3.run("inputs", pid, case, sets)
    probs = basic_problems(r["rc"], r["err"], (2,), p3.args.timeout)
    msg = error_message(r["err"], 2) if r["rc"] == 2 else ""
    if r["rc"] == 2 and key not in msg:
        probs.append("the message does not name %s: %s" % (key, msg[:160]))
    if r["rc"] == 2 and expect_finite and "finite" not in msg:
        probs.append("inf: the message does not say 'must be finite': %s" % msg[:160])
    if r["rc"] == 2:
        probs += [p for p in verify_failure(r["dir"], 2, r["err"])[0]]
    p3.record("inputs", pid, r["cmd"], probs, r["rc"], r["dt"], r["err"], note=" ".join(sets))


def section_inputs(p3):
    args = p3.args
    pts = []
    variants = ("annular",) if args.smoke else ("planar_shear", "planar_shear_gravity", "annular", "chute", "split_bottom")
    for vi, variant in enumerate(variants):
        small = ["grid.nr=20", "grid.nz=10"] if variant == "split_bottom" else ["grid.n=20"]
        for ki, (key, is_int) in enumerate(numeric_keys(args, variant)):
            solver = key.startswith("solver.")
            if args.smoke and key not in ("solver.rtol", "solver.ftol", "solver.t_end", "solver.mu_eps"):
                continue
            values = ["nan", "inf", "-1"] if solver else (["inf"] if key in NAN_MEANS_UNSET else ["nan", "inf"])
            modes = MODES if solver else (MODES[(vi + ki) % 3],)
            for val in values:
                for mode in modes:
                    if args.smoke and (key, val) not in (("solver.rtol", "inf"), ("solver.ftol", "nan"),
                                                         ("solver.t_end", "-1"), ("solver.mu_eps", "inf")):
                        continue
                    sets = [s for s in small if not s.startswith(key + "=")] + ["case.mode=\"%s\"" % mode,
                                                                                 "%s=%s" % (key, val)]
                    pts.append(("%s_%s_%s_%s" % (variant, key, val, mode), variant, sets, key,
                                val == "inf" and not is_int))
    pts.append(("annular_n_out_1e9", "annular", ["solver.n_out=1e9"], "solver.n_out", False))
    pts.append(("annular_n_out_int", "annular", ["solver.n_out=1000000000", "case.mode=\"transient\""], "solver.n_out",
                False))
    pmap(args, lambda p: input_point(p3, *p), pts)
    names = [("name_300", "x" * 300, 2), ("name_100000", "y" * 100000, 2), ("name_slash", "a/b", 2),
             ("name_dotdot", "..", 2), ("name_100", "z" * 100, 0)]
    for pid, name, want in (names[:2] if args.smoke else names):
        r = p3.run("inputs", pid, "annular", ["case.name=\"%s\"" % name, "grid.n=20"])
        probs = basic_problems(r["rc"], r["err"], (want,), args.timeout)
        if want == 2 and r["rc"] == 2 and "case.name" not in error_message(r["err"], 2):
            probs.append("the message does not name case.name: %s" % error_message(r["err"], 2)[:160])
        if want == 0 and r["rc"] == 0:
            probs += verify_success(r["dir"])[0]
        p3.record("inputs", pid, "ngf run cases/annular.toml --set case.name=<%d chars>" % len(name), probs,
                  r["rc"], r["dt"], r["err"])
    specials = ["dir", "fifo", "/dev/null", "/proc/self/mem", "/dev/zero"]
    for sp in (specials[:2] if args.smoke else specials):
        d = out_dir(args, "inputs", "file_" + sp.strip("/").replace("/", "_"))
        path = sp
        if sp == "dir":
            path = os.path.join(d, "case.toml")
            os.makedirs(path)
        elif sp == "fifo":
            path = os.path.join(d, "case.toml")
            os.mkfifo(path)
        for sub in ("describe", "run"):
            cmd = [args.ngf, sub, path] + (["--out", os.path.join(d, "out")] if sub == "run" else [])
            rc, _, err, dt = run_full(cmd, 10.0)
            probs = basic_problems(rc, err, (2,), 10.0)
            if rc == 2 and path not in error_message(err, 2):
                probs.append("the message does not name the case path: %s" % error_message(err, 2)[:160])
            p3.record("inputs", "file_%s_%s" % (sp, sub), cmd, probs, rc, dt, err)


# --- class 4: near the onset of flow
def describe_values(args, case, sets):
    """{section.key: float} of the resolved case that `ngf describe` prints."""
    rc, out, err, _ = run_full(ngf_cmd(args, "describe", case, sets), args.timeout)
    vals, section = {}, ""
    for line in out.splitlines():
        m = re.match(r"^\[(\w+)\]", line)
        if m:
            section = m.group(1)
            continue
        m = re.match(r"^(\w+) = ([^\s#]+)", line)
        if m and section:
            try:
                vals["%s.%s" % (section, m.group(1))] = float(m.group(2))
            except ValueError:
                pass
    return vals


ONSET_WORDS = ("onset", "no flowing")


def onset_point(p3, pid, case, sets, mode):
    """Exit 0 flowing and converged, or arrested in a transient mode (the summary says there is no
    flowing state: below the arrest level near onset), or exit 3 whose message says onset / no
    flowing state, and never 'stalled'."""
    r = p3.run("onset", pid, case, sets + ["case.mode=\"%s\"" % mode])
    probs = basic_problems(r["rc"], r["err"], (0, 3), p3.args.timeout)
    state = ""
    if r["rc"] == 0:
        vp, s = verify_success(r["dir"], mode)
        probs += vp
        state = (s or {}).get("state", "")
        ok = state == "steady" and s.get("flowing") is True and s.get("converged") is True
        if not ok and not (mode != "steady" and state == "arrested"):
            probs.append("exit 0 with state %r, flowing %r, converged %r" % (state, (s or {}).get("flowing"),
                                                                             (s or {}).get("converged")))
    elif r["rc"] == 3:
        low = r["err"].lower()
        if not any(w in low for w in ONSET_WORDS):
            probs.append("exit 3 whose message does not say onset / no flowing state: %s"
                         % error_message(r["err"], 3)[:200])
        if "stalled" in low:
            probs.append("exit 3 says 'stalled' near onset: %s" % error_message(r["err"], 3)[:200])
        probs += verify_failure(r["dir"], 3, r["err"])[0]
    p3.record("onset", pid, r["cmd"], probs, r["rc"], r["dt"], r["err"], state, " ".join(sets))


def section_onset(p3):
    args = p3.args
    pts = []
    chutes = [("hydrogel", 15.0)] if args.smoke else [("hydrogel", 15.0), ("hydrogel", 25.0), ("glass_beads", 25.0),
                                                       ("glass_beads", 30.0)]
    epss = (1e-3,) if args.smoke else (1e-5, 1e-4, 1e-3, 1e-2, -1e-3)
    modes = ("steady",) if args.smoke else ("steady", "transient-to-steady")
    for preset, theta in chutes:
        base = ["material.preset=\"%s\"" % preset, "geometry.theta_deg=%g" % theta, "grid.n=100"]
        v = describe_values(args, "chute", base)
        hstop = 0.5 * math.pi * v["material.A"] * v["material.d"] / math.sqrt(
            math.tan(math.radians(theta)) - v["material.mu_s"])
        for eps in epss:
            for mode in modes:
                pts.append(("chute_%s_%g_%+g_%s" % (preset, theta, eps, mode), "chute",
                            base + ["geometry.H=%.17g" % (hstop * (1 + eps))], mode))
    deltas = (1e-3, 0.0) if args.smoke else (-1e-2, -1e-6, 0.0, 1e-6, 1e-4, 1e-2)
    for variant in (("planar_shear", "annular") if args.smoke else ("planar_shear", "planar_shear_gravity", "annular")):
        v = describe_values(args, variant, ["grid.n=100"])
        mu_s, P = v["material.mu_s"], v["pressure.P_top"]
        for dlt in deltas:
            if variant == "annular":
                R = v["geometry.R_i"]
                drive = ["drive.kind=\"torque\"", "drive.inner_speed=nan",
                         "drive.inner_torque=%.17g" % (mu_s * (1 + dlt) * P * 2 * math.pi * R * R)]
            else:
                drive = ["drive.kind=\"stress\"", "drive.wall_speed=nan", "drive.wall_stress=%.17g" % (mu_s * (1 + dlt) * P)]
            for mode in modes:
                pts.append(("%s_stress_%+g_%s" % (variant, dlt, mode), variant, ["grid.n=100"] + drive, mode))
    pmap(args, lambda p: onset_point(p3, *p), pts)


# --- class 5: written transient states consistent; the chute's surface velocity at second order
def transient_point(p3, pid, case, sets):
    """A transient whose written snapshots must each be consistent (momentum_check)."""
    r = p3.run("transient", pid, case, sets + ["case.mode=\"transient\""])
    probs = basic_problems(r["rc"], r["err"], (0,), p3.args.timeout)
    worst = 0.0
    if r["rc"] == 0:
        probs += verify_success(r["dir"], "transient")[0]
        name = (r["summary"] or {}).get("case", CASE_NAME.get(case, case))
        try:
            bad, worst = momentum_check(os.path.join(r["dir"], name + ".h5"))
            probs += bad
        except Exception as e:  # noqa: BLE001
            probs.append("cannot check the HDF5 file: %s" % e)
    p3.record("transient", pid, r["cmd"], probs, r["rc"], r["dt"], r["err"],
              note=" ".join(sets) + " max deviation %.2g" % worst)


def face_pressures(P, faces, centres):
    """P at every face as ngf's model takes it: linear between the centres of interior faces,
    extrapolated linearly from the two cells next to a wall, never below half the wall cell's P."""
    n = len(centres)
    Pf = [0.0] * (n + 1)
    for k in range(1, n):
        a = (faces[k] - centres[k - 1]) / (centres[k] - centres[k - 1])
        Pf[k] = P[k - 1] + a * (P[k] - P[k - 1])
    if n > 1:
        lo = P[0] + (faces[0] - centres[0]) * (P[1] - P[0]) / (centres[1] - centres[0])
        hi = P[n - 1] + (faces[n] - centres[n - 1]) * (P[n - 1] - P[n - 2]) / (centres[n - 1] - centres[n - 2])
    else:
        lo = hi = P[0]
    Pf[0], Pf[n] = max(lo, 0.5 * P[0]), max(hi, 0.5 * P[n - 1])
    return Pf


def consistent_w(g, P, faces, centres, w_lo, w_hi, body):
    """w solving ngf's discrete planar momentum balance for the fluidity g (face coefficient
    P_f / (dL gL + dR gR), P_f the face pressure; a still or moving wall at the low end; at the high
    end a wall at w_hi or, body given, a free surface), and the shear stress through the low wall."""
    n = len(centres)
    Pf = face_pressures(P, faces, centres)
    d_lo = [centres[i] - faces[i] for i in range(n)]
    d_hi = [faces[i + 1] - centres[i] for i in range(n)]
    # resistance of face k (the inverse of its coefficient): wall faces d g / P_f
    res = [d_lo[0] * g[0] / Pf[0]] + [(d_hi[k - 1] * g[k - 1] + d_lo[k] * g[k]) / Pf[k] for k in range(1, n)]
    res.append(d_hi[n - 1] * g[n - 1] / Pf[n])
    if body is not None:  # free surface: the flux through face k carries the weight above it
        flux = [body * (faces[-1] - faces[k]) for k in range(n + 1)]
    else:  # two walls: one uniform flux from the speed difference over the total resistance
        flux = [(w_hi - w_lo) / sum(res)] * (n + 1)
    w, prev = [], w_lo
    for i in range(n):  # across face i (the wall face for i = 0) to centre i
        prev = prev + flux[i] * res[i]
        w.append(prev)
    return w, flux[0]


def momentum_check(path, final=False):
    """Problems of the written snapshots (w against the momentum solution for the written g, and the
    written wall shear stress against that solution's), and the largest relative deviation.
    final: the final fields instead (a check of this recomputation on a steady state)."""
    import h5py
    probs, worst = [], 0.0
    with h5py.File(path, "r") as h:
        faces, centres, P = h["grid/faces"][()], h["grid/centres"][()], h["fields/P"][()]
        text = h["case"].asstr()[()]
        if final:
            times, W, G = [float("nan")], [h["fields/w"][()]], [h["fields/g"][()]]
            tau_series = [json.load(open(os.path.join(os.path.dirname(path), "summary.json")))["wall_shear_stress_Pa"]]
        else:
            times, W, G = h["series/time"][()], h["series/w"][()], h["series/g"][()]
            tau_series = h["series/wall_shear_stress"][()]
    import tomllib
    c = tomllib.loads(text)
    body, w_hi = None, None
    if c["case"]["scene"] == "chute":
        m = c["material"]
        body = m["phi"] * m["drho"] * c["gravity"]["G"] * math.sin(math.radians(c["geometry"]["theta_deg"]))
    else:
        w_hi = c["drive"]["wall_speed"]
    for k, t in enumerate(times):
        w, tau = consistent_w(list(G[k]), list(P), faces, centres, 0.0, w_hi, body)
        scale = max(abs(x) for x in w) or 1.0
        dev = max(abs(a - b) for a, b in zip(w, W[k])) / scale
        dtau = abs(abs(tau_series[k]) - abs(tau)) / max(abs(tau), 1e-300)
        worst = max(worst, dev, dtau)
        if (dev > AGREE or dtau > AGREE) and len(probs) < 3:
            probs.append("t = %.4g s: written w is %.2g (relative to max |w|) from the momentum solution for the "
                         "written g; wall shear stress %.9g vs %.9g Pa (relative %.2g)"
                         % (t, dev, tau_series[k], tau, dtau))
    return probs, worst


def section_transient(p3):
    args = p3.args
    try:
        import h5py  # noqa: F401 (Debian's python3-h5py, which scripts/setup.sh installs)
    except ImportError:
        p3.stats["notes"].append("issue10 transient: skipped, no h5py for /usr/bin/python3 (scripts/setup.sh installs it)")
        return
    times = "[0.0001, 0.001, 0.005, 0.018, 0.05, 0.2, 1, 5, 20, 100]"
    pts = [("chute_start_up", "chute", ["grid.n=100", "solver.output_times=%s" % times]),
           ("planar_gravity_start_up", "planar_shear_gravity", ["grid.n=100", "solver.output_times=%s" % times])]
    if not args.smoke:
        pts += [("chute_theta20_t0_0.1", "chute", ["grid.n=80", "geometry.theta_deg=20", "material.t0=0.1"]),
                ("chute_estimate_start", "chute", ["grid.n=80", "initial.kind=\"estimate\"", "solver.n_out=60"]),
                ("planar_gravity_fast_wall", "planar_shear_gravity", ["grid.n=80", "drive.wall_speed=0.05",
                                                                      "grid.cluster=\"high\"", "grid.beta=3"]),
                ("planar_gravity_uniform_start", "planar_shear_gravity", ["grid.n=80", "initial.kind=\"uniform\"",
                                                                          "initial.g=1e-8"])]
    # the recomputation itself, on steady states (KINSOL: momentum solved to the residual tolerance)
    for case in ("chute", "planar_shear_gravity"):
        r = p3.run("transient", "checker_on_steady_" + case, case, ["grid.n=100", "case.mode=\"steady\""])
        probs = basic_problems(r["rc"], r["err"], (0,), args.timeout)
        worst = 0.0
        if r["rc"] == 0:
            bad, worst = momentum_check(os.path.join(r["dir"], CASE_NAME[case] + ".h5"), final=True)
            probs += ["the checker itself: " + b for b in bad]
        p3.record("transient", "checker_on_steady_" + case, r["cmd"], probs, r["rc"], r["dt"], r["err"],
                  note="max deviation %.2g" % worst)
    pmap(args, lambda p: transient_point(p3, *p), pts)
    levels = (200, 400, 800) if args.smoke else (200, 400, 800, 1600)
    ws = []
    for n in levels:
        r = p3.run("transient", "chute_surface_n%d" % n, "chute", ["grid.n=%d" % n])
        # the flow rate (the integral of w over the layer, down to the free surface): the top
        # cell's speed (summary w_wall) sits at H - h/2 and moves with the grid at first order
        # (the shear rate does not vanish at the surface), so it is no measure of the order
        ws.append((r["summary"] or {}).get("flow_rate_m2_per_s"))
    if all(isinstance(w, float) for w in ws):
        orders = [math.log2(abs(ws[k] - ws[k + 1]) / abs(ws[k + 1] - ws[k + 2])) if ws[k + 1] != ws[k + 2] else 99
                  for k in range(len(ws) - 2)]
        probs = ["observed order %.3g of the chute's flow rate between n = %d and %d (second order expected)"
                 % (p, levels[k], levels[k + 2]) for k, p in enumerate(orders) if not 1.8 <= p <= 2.6]
    else:
        probs = ["a steady chute run failed: flow rates %s" % ws]
    p3.record("transient", "chute_surface_order", "ngf run cases/chute.toml --set grid.n=%s" % "|".join(map(str, levels)),
              probs, note="flow rates %s" % ws)


# --- class 6: the parser and the sizes (what the fuzzer found), each a clean input error
def section_parse(p3):
    args = p3.args
    d = out_dir(args, "parse", "files")
    base = open(os.path.join(CASES, "annular.toml")).read()
    texts = [("dotted_key_31000", base + "\n[case]\n" + ".".join(["k"] * 31000) + " = 1\n"),
             ("header_31000", base + "\n[" + ".".join(["h"] * 31000) + "]\n"),
             ("nested_arrays_100000", base.replace("probes = []", "probes = " + "[" * 100000 + "]" * 100000)),
             ("inline_tables_100000", base.replace("probes = []", "probes = " + "{a=" * 100000 + "1" + "}" * 100000))]
    pts = []
    for pid, text in (texts[:2] if args.smoke else texts):
        path = os.path.join(d, pid + ".toml")
        with open(path, "w") as f:
            f.write(text)
        pts.append((pid, path, [], "describe", (2,), None))
    pts += [("grid_nr_4294967300", "split_bottom", ["grid.nr=4294967300"], "describe", (2,), "grid.nr"),
            ("grid_nr_nz_overflow", "split_bottom", ["grid.nr=3037000500", "grid.nz=3037000500"], "describe", (2,),
             "grid.n"),
            ("grid_n_int64_max", "annular", ["grid.n=9223372036854775807"], "describe", (2,), "grid.n"),
            ("n_out_1e9_run", "annular", ["solver.n_out=1000000000", "case.mode=\"transient\""], "run", (2,),
             "solver.n_out"),
            ("series_10000", "annular", ["series.key=\"drive.inner_speed\"", "series.values=[%s]"
                                         % ", ".join("%.6g" % (0.01 * (1 + 1e-4 * j)) for j in range(10000))],
             "describe", (0, 2), None),
            ("describe_n_1e6", "annular", ["grid.n=1000000"], "describe", (0,), None),
            ("set_newline_name", "annular", ["case.name=\"a\nb\""], "run", (2,), "case.name"),
            ("set_newline_table", "annular", ["grid.n=40\n[bogus]\nx = 1"], "run", (2,), "--set")]
    if args.smoke:
        pts = [p for p in pts if p[0] in ("dotted_key_31000", "header_31000", "grid_nr_4294967300", "set_newline_name")]

    def one(p):
        pid, case, sets, sub, allowed, word = p
        r = p3.run("parse", pid, case, sets, sub=sub, timeout=max(args.timeout, 30.0))
        probs = basic_problems(r["rc"], r["err"], allowed, max(args.timeout, 30.0))
        msg = error_message(r["err"], 2) if r["rc"] == 2 else ""
        if r["rc"] == 2 and not msg:
            probs.append("exit 2 without a message")
        if word and r["rc"] == 2 and word not in msg:
            probs.append("the message does not name %s: %s" % (word, msg[:160]))
        p3.record("parse", pid, r["cmd"] if len(" ".join(r["cmd"])) < 400 else pid, probs, r["rc"], r["dt"], r["err"])
    pmap(args, one, pts)
    # `ngf run --set k=v CASE`: the case path after the --set list
    dd = out_dir(args, "parse", "set_first")
    cmd = [args.ngf, "run", "--set", "grid.n=40", os.path.join(CASES, "annular.toml"), "--out", dd]
    rc, _, err, dt = run_full(cmd, args.timeout)
    probs = basic_problems(rc, err, (0, 2), args.timeout)
    if rc == 0 and not os.path.isfile(os.path.join(dd, "annular.h5")):
        probs.append("exit 0 but not the case given: %s" % ", ".join(sorted(os.listdir(dd))))
    if rc == 2 and not error_message(err, 2):
        probs.append("exit 2 without a message")
    p3.record("parse", "set_before_case", cmd, probs, rc, dt, err)


def part3(args, rows, fails, stats):
    p3 = Part3(args, rows, fails, stats)
    fns = {"grids": section_grids, "txn": section_txn, "inputs": section_inputs, "onset": section_onset,
           "transient": section_transient, "parse": section_parse}
    for name in args.issue10:
        t = time.monotonic()
        fns[name](p3)
        p3.stats["issue10"].setdefault(name, {"points": 0, "failed": 0})["time"] = time.monotonic() - t


# ----------------------------------------------------------------------------- main
def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=None, help="parameter-extreme runs (240)")
    ap.add_argument("--fuzz", type=int, default=None, help="fuzzed case files (60)")
    ap.add_argument("--seed", type=int, default=12345)
    ap.add_argument("--ngf", default=os.path.join(REPO, "build", "ngf"))
    ap.add_argument("--out", default="/tmp/ngf-stress")
    ap.add_argument("--timeout", type=float, default=60.0, help="per run [s]")
    ap.add_argument("--smoke", action="store_true", help="~25 runs + ~10 fuzzed files (CTest)")
    ap.add_argument("--xcheck-every", type=int, default=None,
                    help="cross-check every k-th verified 1D steady solve against IDA's long-time limit "
                         "(default 3; smoke 1; 0: none)")
    ap.add_argument("--issue10", default=None,
                    help="part 3 sections, comma-separated from %s, or all / none (default: all; --smoke: none)"
                         % ",".join(SECTIONS))
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel runs in part 3")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args()
    sel = args.issue10 if args.issue10 is not None else ("none" if args.smoke else "all")
    args.issue10 = list(SECTIONS) if sel == "all" else [] if sel == "none" else [x.strip() for x in sel.split(",")]
    unknown = [x for x in args.issue10 if x not in SECTIONS]
    if unknown:
        ap.error("--issue10: unknown section(s) %s (sections: %s)" % (", ".join(unknown), ", ".join(SECTIONS)))
    if args.count is None:
        args.count = 25 if args.smoke else 240
    if args.fuzz is None:
        args.fuzz = 10 if args.smoke else 60
    if args.xcheck_every is None:
        args.xcheck_every = 1 if args.smoke else 3
    args.ngf = os.path.abspath(args.ngf)
    if not os.access(args.ngf, os.X_OK):
        print("stress: ngf not found or not executable: %s" % args.ngf, file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    rows, fails = [], []
    stats = {"count": {}, "input": {}, "solver": {}, "fuzz": {}, "fuzz_input": {},
             "notes": [], "xcheck": {}}
    t0 = time.monotonic()
    runs = gen_runs(args.count, args.seed, args.smoke)
    stress_runs(args, runs, rows, fails, stats)
    fuzz(args, args.fuzz, args.seed, rows, fails, stats)
    part3(args, rows, fails, stats)
    wall = time.monotonic() - t0

    csvp = os.path.join(args.out, "stress.csv")
    with open(csvp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()) if rows else ["part"])
        w.writeheader()
        w.writerows(rows)

    c = stats["count"]
    print("ngf stress suite: %d runs, %d fuzzed files, seed %d, %.1f s"
          % (len(runs), args.fuzz, args.seed, wall))
    print("  converged (steady, verified)   %d" % c.get("steady", 0))
    print("  transient ok                   %d" % c.get("transient", 0))
    print("  arrested ok                    %d" % c.get("arrested", 0))
    print("  refused, input error           %d" % c.get("input", 0))
    for k, v in sorted(stats["input"].items(), key=lambda kv: -kv[1]):
        print("      %4d  %s" % (v, k))
    print("  solver error                   %d" % c.get("solver", 0))
    for k, v in sorted(stats["solver"].items(), key=lambda kv: -kv[1]):
        print("      %4d  %s" % (v, k))
    print("  fuzz outcomes:", ", ".join("%s %d" % kv for kv in sorted(stats["fuzz"].items())))
    for k, v in sorted(stats["fuzz_input"].items(), key=lambda kv: -kv[1]):
        print("      %4d  %s" % (v, k))
    print("  cross-checks of steady solves against IDA's long-time limit:",
          ", ".join("%s %d" % kv for kv in sorted(stats["xcheck"].items())) or "none")
    print("  verified steady states closest to their residual tolerance (residual / tolerance):")
    close = [r for r in rows if r.get("residual_over_tolerance")]
    for r in sorted(close, key=lambda r: -float(r["residual_over_tolerance"]))[:5]:
        print("    %9s  %s %s %s" % (r["residual_over_tolerance"], r["part"], r["id"], r["overrides"][:150]))
    print("  slowest runs:")
    for r in sorted(rows, key=lambda r: -float(r["time_s"]))[:10]:
        print("    %7.2f s  exit %-7s %-9s %s %s %s" % (float(r["time_s"]), r["exit"], r["state"],
                                                   r["part"], r["id"], r["overrides"][:150]))
    for name, st in stats.get("issue10", {}).items():
        print("  issue 10 %-10s %4d points, %4d failed (%.1f s)" % (name, st["points"], st["failed"], st.get("time", 0)))
    for n in stats["notes"]:
        print("  note (not a failure): " + n)
    print("  failures                       %d" % len(fails))
    for what, line, probs, detail in fails:
        print("  FAIL %s: %s" % (what, "; ".join(probs)))
        print("       %s" % line)
        for d in detail:
            print("       | %s" % d)
    print("  csv: %s" % csvp)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
