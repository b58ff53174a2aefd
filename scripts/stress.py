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
Any other exit (a crash, a timeout, exit 1, a sanitizer's exit 99 under
scripts/test_sanitized.sh) fails, and so does a sanitizer report on stderr whatever the exit
code; the failure listing shows that stderr (the sanitizer report in full).

Prints the counts (verified, refused with reason, solver errors with reason, failures), the
verified steady states closest to their residual tolerance, the slowest runs and every failure
with its command line; writes every run to OUT/stress.csv.

Standard library only. Exit status 1 if any failure, else 0.

    scripts/stress.py [--count 240] [--fuzz 60] [--seed 12345] [--ngf build/ngf]
                      [--out /tmp/ngf-stress] [--timeout 60] [--smoke]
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
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args()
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
