#!/usr/bin/python3
"""The result set of a run is one unit: a test of the output transaction of `ngf run`.

Usage: check_output_transaction.py NGF_EXE SOURCE_DIR WORK_DIR [--kills N] [--races N]

(a) kills: a small planar-shear case and a small split-bottom case run with the test hook
    NGF_TEST_SLOW_OUTPUT_MS (the writer sleeps before each file), and each run is killed with
    SIGKILL at a random instant of its whole run (start-up, solve, output, commit), N times per
    case (the first half into a new directory, the second over a complete result). After every
    kill the output directory holds nothing (only before any run completed), or exactly one
    complete result whose summary.json, HDF5 file (root attribute run_id and the case text),
    resolved case (first comment line) and XDMF (2D) come from the same run; never a mix, never
    a file under a temporary name. A complete result never goes back to nothing.
(b) races: two runs started at once into one directory, N times: one succeeds, the other exits
    2 at once with "is in use by another ngf run", and the directory holds the successful result.
(c) an output directory whose parent cannot be written, and a 300-character case.name, fail
    before the solve: the case would fail in the solver (exit 3), so exit 2 shows the check came
    first; the message names the path or the key.
(d) a directory holding files that are not an ngf result (also as `--out .`) is refused (exit 2)
    and left as it was; `--out .` is refused as the working directory.
Exits 1 with the reasons when a check fails.
"""
import json
import os
import pathlib
import random
import shutil
import signal
import subprocess
import sys
import time

import h5py

NGF, SRC, WORK = (pathlib.Path(a).resolve() for a in sys.argv[1:4])
KILLS = int(sys.argv[sys.argv.index("--kills") + 1]) if "--kills" in sys.argv else 40
RACES = int(sys.argv[sys.argv.index("--races") + 1]) if "--races" in sys.argv else 10
SLOW_MS = 40
CASES = {
    "planar_shear": ([str(SRC / "cases/planar_shear.toml"), "--set", "grid.n=40"], False),
    "split_bottom": ([str(SRC / "cases/split_bottom.toml"), "--set", "grid.nr=32", "--set", "grid.nz=16"], True),
}
# a case that fails in the solver (no steady state by t_end): exit 3 if the solve is reached
SOLVER_FAILS = ["--set", "case.mode=\"transient-to-steady\"", "--set", "solver.t_end=1e-3"]
failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL:", msg)


def start(args, out, slow_ms=SLOW_MS, cwd=None, user=None):
    env = dict(os.environ, NGF_TEST_SLOW_OUTPUT_MS=str(slow_ms))
    cmd = [str(NGF), "run", *args] + (["--out", str(out)] if out is not None else [])
    return subprocess.Popen(cmd, env=env, cwd=cwd or WORK, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=user)


def run(args, out, **kw):
    p = start(args, out, **kw)
    so, se = p.communicate()
    return p.returncode, so, se


def first_line_id(text):
    line = text.splitlines()[0] if text else ""
    return line.split()[3] if line.startswith("# run_id = ") else None


def inspect(target, name, two_d):
    """('none', None), ('result', id) or ('error', id); raises AssertionError on anything else."""
    if not target.exists():
        return "none", None
    files = set(os.listdir(target))
    assert not [f for f in files if f.endswith(".partial")], f"temporary files in a result: {sorted(files)}"
    resolved = target / f"{name}.resolved.toml"
    if "error.json" in files:
        assert files <= {"error.json", resolved.name}, f"an error record beside other files: {sorted(files)}"
        rid = json.loads((target / "error.json").read_text())["run_id"]
        if resolved.exists():
            assert first_line_id(resolved.read_text()) == rid, "resolved case of another run beside error.json"
        return "error", rid
    expected = {resolved.name, f"{name}.h5", f"{name}.xdmf", "summary.json"}  # every scene writes XDMF
    assert files == expected, f"incomplete or mixed result: {sorted(files)}, expected {sorted(expected)}"
    rid = json.loads((target / "summary.json").read_text())["run_id"]
    assert first_line_id(resolved.read_text()) == rid, "resolved case and summary.json from different runs"
    with h5py.File(target / f"{name}.h5", "r") as f:
        assert f.attrs["run_id"] == rid, f"HDF5 run_id {f.attrs['run_id']} != summary.json's {rid}"
        assert first_line_id(f["case"].asstr()[()]) == rid, "the HDF5 file's case text is of another run"
        assert f["fields/w"].size > 0 and f["fields/g"].size == f["fields/w"].size
    assert f'{name}.h5:/fields/w' in (target / f"{name}.xdmf").read_text(), "the XDMF file does not name the HDF5 file"
    return "result", rid


def stages(target):
    return [p.name for p in target.parent.iterdir() if p.name.startswith(f".{target.name}.ngf-stage-")]


def kills(name, args, two_d):
    target = WORK / f"kill_{name}"
    t0 = time.monotonic()
    rc, _, se = run(args, WORK / f"timing_{name}")
    duration = time.monotonic() - t0
    if rc != 0:
        return fail(f"{name}: the run to time fails ({rc}): {se}")
    seen, completed, early = None, 0, 0
    for k in range(KILLS):
        if k == KILLS // 2:  # the second half replaces a complete result in any case
            rc, _, se = run(args, target, slow_ms=0)
            if rc != 0:
                return fail(f"{name}: a complete run after {k} kills fails ({rc}): {se}")
            seen = inspect(target, name, two_d)[1]
        p = start(args, target)
        time.sleep(random.uniform(0.0, duration))
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
        else:
            early += 1
        p.communicate()
        try:
            state, rid = inspect(target, name, two_d)
        except AssertionError as e:
            return fail(f"{name}, kill {k}: {e}")
        if state == "none" and seen is not None:
            return fail(f"{name}, kill {k}: the previous result is gone and no new one replaced it")
        if state == "error":
            return fail(f"{name}, kill {k}: an error record after a kill (the run has no error)")
        if state == "result" and rid != seen:
            completed += 1
            seen = rid
    rc, _, se = run(args, target, slow_ms=0)
    if rc != 0 or inspect(target, name, two_d)[0] != "result":
        return fail(f"{name}: a run after the kills fails ({rc}): {se}")
    if stages(target):
        return fail(f"{name}: staging directories left after a complete run: {stages(target)}")
    print(f"{name}: {KILLS} kills over {duration:.2f} s runs, {completed} left a new complete result, "
          f"{early} ran to the end before the kill; every state was one complete result or none")


def races():
    name, (args, two_d) = "planar_shear", CASES["planar_shear"]
    target = WORK / "race"
    for k in range(RACES):
        ps = [start(args, target, slow_ms=250) for _ in range(2)]
        outs = [p.communicate() for p in ps]
        codes = sorted(p.returncode for p in ps)
        if codes != [0, 2]:
            return fail(f"race {k}: exit codes {codes}, expected one 0 and one 2: {[o[1] for o in outs]}")
        loser = outs[[p.returncode for p in ps].index(2)][1]
        if "is in use by another ngf run (pid" not in loser:
            return fail(f"race {k}: the refused run does not say why: {loser}")
        try:
            if inspect(target, name, two_d)[0] != "result":
                return fail(f"race {k}: no complete result after the race")
        except AssertionError as e:
            return fail(f"race {k}: {e}")
        if stages(target):
            return fail(f"race {k}: staging directories left: {stages(target)}")
    print(f"races: {RACES} pairs of concurrent runs, each time one result and one clear refusal (exit 2)")


def as_nobody():
    os.setgid(65534)
    os.setuid(65534)


def before_the_solve():
    args = CASES["planar_shear"][0] + SOLVER_FAILS
    rc, _, se = run(args, None)
    if rc != 3:
        return fail(f"the solver-failing case should fail in the solver (3), got {rc}: {se}")
    # a parent that is a file
    (WORK / "a_file").write_text("x")
    rc, _, se = run(args, WORK / "a_file" / "res")
    if rc != 2 or str(WORK / "a_file") not in se or "Not a directory" not in se:
        fail(f"an output directory under a file: exit {rc} (expected 2 before the solve), message: {se}")
    # a read-only parent (as root, the run drops to user nobody so that permissions bind)
    ro = WORK / "read_only"
    ro.mkdir()
    ro.chmod(0o555)
    user = as_nobody if os.geteuid() == 0 else None
    rc, _, se = run(args, ro / "res", user=user, cwd="/")
    ro.chmod(0o755)
    if rc != 2 or str(ro) not in se or "Permission denied" not in se:
        fail(f"a read-only parent: exit {rc} (expected 2 before the solve), message: {se}")
    # a case name too long for the file system: with --out, and as the default directory's name
    long_name = ["--set", f'case.name="{"n" * 300}"']
    target = WORK / "long_name"
    rc, _, se = run(args + long_name, target)
    # refused at load (at most 200 characters) or by the name check before the solve
    too_long = ("too long" in se.lower() or "at most" in se)
    if rc != 2 or "case.name" not in se or not too_long:
        fail(f"a 300-character case.name: exit {rc} (expected 2 before the solve), message: {se}")
    elif set(os.listdir(target)) != {"error.json"}:
        fail(f"a 300-character case.name leaves {os.listdir(target)}, expected the error record only")
    (WORK / "cwd").mkdir()
    rc, _, se = run(args + long_name, None, cwd=WORK / "cwd")
    if rc != 2 or "case.name" not in se or not ("too long" in se.lower() or "at most" in se):
        fail(f"a 300-character case.name as the output directory: exit {rc} (expected 2), message: {se}")
    print("before the solve: an unwritable parent and an overlong case.name are refused (exit 2) with the path or key")


def protection():
    args = CASES["planar_shear"][0]
    mine = WORK / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("my notes")
    for out, cwd in ((mine, WORK), (pathlib.Path("."), mine)):
        rc, _, se = run(args, out, cwd=cwd)
        if rc != 2 or "not an ngf result (e.g. 'notes.txt')" not in se and "working directory" not in se:
            fail(f"--out {out} (cwd {cwd}) holding notes.txt: exit {rc}, message: {se}")
        if sorted(os.listdir(mine)) != ["notes.txt"] or (mine / "notes.txt").read_text() != "my notes":
            fail(f"--out {out}: the user's directory was changed: {os.listdir(mine)}")
    empty = WORK / "empty_cwd"
    empty.mkdir()
    rc, _, se = run(args, pathlib.Path("."), cwd=empty)
    if rc != 2 or "working directory" not in se or os.listdir(empty):
        fail(f"--out . (an empty working directory): exit {rc}, message: {se}")
    print("protection: directories with other files and the working directory are never replaced")


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    WORK.mkdir(parents=True)
    WORK.chmod(0o755)
    random.seed(int.from_bytes(os.urandom(4), "little"))
    for name, (args, two_d) in CASES.items():
        kills(name, args, two_d)
    races()
    before_the_solve()
    protection()
    if failures:
        print(f"{len(failures)} failure(s)")
        sys.exit(1)
    shutil.rmtree(WORK, ignore_errors=True)
    print("output transaction ok")


main()
