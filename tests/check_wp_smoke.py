#!/usr/bin/python3
"""CTest smoke test of the work-precision benchmark (`ngf bench --wp --smoke`).

Runs the benchmark at its smoke size into OUT and checks what it wrote: the four CSV files
with their headers, every run ok with finite, non-negative errors and positive times; the
accuracy trends that must hold at any size (no timing assertions):
  - steady sweep: on every scene whose solution is not reproduced exactly by the scheme, the
    field error on the finest grid is below the coarsest grid's, per strategy;
  - solver sweep: the tight ftol is at least as accurate as the loose one (Newton strategies);
  - transient sweep: the error falls with rtol;
  - probe sweep (2D): the probe error falls with the grid, the in-run Richardson value beats the
    grid value on the finest grid;
and, when matplotlib is present, that scripts/plot_bench.py draws the four PNG files.

    tests/check_wp_smoke.py NGF OUT
"""

import csv
import math
import os
import subprocess
import sys

HEADERS = {
    "wp_steady.csv": "case,scene,strategy,grid,unknowns,min_wall_s,floor_s,ratio_to_floor,err_w,err_g,err_scalar,scalar,status",
    "wp_solver.csv": "case,scene,grid,strategy,parameter,value,min_wall_s,floor_s,ratio_to_floor,err_w,err_g,status",
    "wp_transient.csv": "case,scene,grid,rtol,min_wall_s,floor_s,ratio_to_floor,ida_steps,err_w,err_g,status",
    "wp_probes.csv": "case,scene,grid,unknowns,min_wall_s,floor_s,ratio_to_floor,err_probe,err_richardson,estimate,"
    "err_torque,err_torque_extrapolated,status",
}
failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL:", msg)


def rows(out, name):
    path = os.path.join(out, name)
    with open(path) as f:
        header = f.readline().strip()
        if header != HEADERS[name]:
            fail(f"{name}: header {header!r}")
        f.seek(0)
        return list(csv.DictReader(f))


def num(r, key):
    try:
        return float(r[key])
    except ValueError:
        return math.nan


def main():
    ngf, out = sys.argv[1], sys.argv[2]
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    cmd = [ngf, "bench", "--wp", "--smoke", "--no-plot", "--cases", os.path.join(repo, "cases"), "--out", out]
    p = subprocess.run(cmd, capture_output=True, text=True)
    print(p.stdout[-3000:])
    if p.returncode != 0:
        print(p.stderr)
        fail(f"ngf bench --wp --smoke exited with {p.returncode}")
        return 1
    data = {name: rows(out, name) for name in HEADERS}
    for name, rs in data.items():
        if not rs:
            fail(f"{name}: no rows")
        for r in rs:
            where = f"{name}: {r['case']} {r.get('strategy', '')} {r['grid']}"
            if r["status"] != "ok":
                fail(f"{where}: {r['status']}")
                continue
            if not (num(r, "min_wall_s") > 0 and num(r, "floor_s") > 0):
                fail(f"{where}: time or floor not positive")
            for k in ("err_probe", "err_richardson") if name == "wp_probes.csv" else ("err_w", "err_g"):
                if not (num(r, k) >= 0):
                    fail(f"{where}: {k} = {r[k]}")
    cases = sorted({r["case"] for r in data["wp_steady.csv"]})
    if "split_bottom" not in cases or len(cases) < 5:
        fail(f"steady sweep covers {cases}")
    # steady sweep: the error falls with the grid (unless the scheme is exact for the scene)
    for case in cases:
        for strategy in sorted({r["strategy"] for r in data["wp_steady.csv"] if r["case"] == case}):
            rs = [r for r in data["wp_steady.csv"] if r["case"] == case and r["strategy"] == strategy]
            rs.sort(key=lambda r: int(r["unknowns"]))
            e0, e1 = num(rs[0], "err_w"), num(rs[-1], "err_w")
            if e0 < 1e-10:
                continue  # reproduced exactly (homogeneous shear): nothing to converge
            if not (e1 < e0):
                fail(f"steady {case} {strategy}: err_w {e0:.3g} on {rs[0]['grid']} -> {e1:.3g} on {rs[-1]['grid']}")
            q0, q1 = num(rs[0], "err_scalar"), num(rs[-1], "err_scalar")
            if not (q1 < q0):
                fail(f"steady {case} {strategy}: err_scalar {q0:.3g} -> {q1:.3g}")
    # solver sweep: tighter ftol, no worse an answer
    for case in cases:
        for strategy in ("kinsol", "sequencing", "ptc"):
            rs = [r for r in data["wp_solver.csv"] if r["case"] == case and r["strategy"] == strategy]
            rs.sort(key=lambda r: -num(r, "value"))
            if len(rs) < 2:
                fail(f"solver {case} {strategy}: {len(rs)} points")
                continue
            loose, tight = num(rs[0], "err_w"), num(rs[-1], "err_w")
            if not (tight <= max(loose, 1e-12)):
                fail(f"solver {case} {strategy}: err_w {loose:.3g} at ftol {rs[0]['value']} -> {tight:.3g} at {rs[-1]['value']}")
            if not (tight < 1e-8):
                fail(f"solver {case} {strategy}: err_w {tight:.3g} at ftol {rs[-1]['value']} (the converged state differs)")
    # transient sweep: the error falls with rtol
    for case in cases:
        rs = [r for r in data["wp_transient.csv"] if r["case"] == case]
        rs.sort(key=lambda r: -num(r, "rtol"))
        e0, e1 = num(rs[0], "err_g"), num(rs[-1], "err_g")
        if not (e1 < e0):
            fail(f"transient {case}: err_g {e0:.3g} at rtol {rs[0]['rtol']} -> {e1:.3g} at {rs[-1]['rtol']}")
    # probe sweep (2D cases): the error falls with the grid, and on the finest grid the in-run
    # Richardson value is the better one
    probe_cases = sorted({r["case"] for r in data["wp_probes.csv"]})
    if "split_bottom" not in probe_cases:
        fail(f"probe sweep covers {probe_cases}")
    for case in probe_cases:
        rs = sorted((r for r in data["wp_probes.csv"] if r["case"] == case), key=lambda r: int(r["unknowns"]))
        e0, e1, r1 = num(rs[0], "err_probe"), num(rs[-1], "err_probe"), num(rs[-1], "err_richardson")
        if not (e1 < e0):
            fail(f"probes {case}: err_probe {e0:.3g} on {rs[0]['grid']} -> {e1:.3g} on {rs[-1]['grid']}")
        if not (r1 < e1):
            fail(f"probes {case}: Richardson error {r1:.3g} not below the grid value's {e1:.3g} on {rs[-1]['grid']}")
        t0, t1 = num(rs[0], "err_torque"), num(rs[-1], "err_torque")
        if not (t1 < t0):
            fail(f"probes {case}: torque error {t0:.3g} on {rs[0]['grid']} -> {t1:.3g} on {rs[-1]['grid']}")
        if not (num(rs[-1], "err_torque_extrapolated") >= 0):
            fail(f"probes {case}: no extrapolated torque on {rs[-1]['grid']} (its levels are multiples of 20 x 10)")
    # the diagrams (only where Debian's matplotlib is present)
    try:
        import matplotlib  # noqa: F401
        have_mpl = True
    except ImportError:
        have_mpl = False
    if have_mpl:
        p = subprocess.run([sys.executable, os.path.join(repo, "scripts", "plot_bench.py"), out], capture_output=True, text=True)
        if p.returncode != 0:
            fail(f"plot_bench.py exited with {p.returncode}: {p.stderr[-500:]}")
        for name in HEADERS:
            png = os.path.join(out, name.replace(".csv", ".png"))
            if not (os.path.exists(png) and os.path.getsize(png) > 1000):
                fail(f"no figure {png}")
    print(f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
