#!/usr/bin/python3
"""Layering check: each layer includes only itself and the layers before it.

Order: physics -> mesh -> discretization -> model -> solvers -> config -> io -> scenes -> sim -> studies -> app
(ngf/errors.hpp and ngf/version.hpp are shared by all). Run from the source tree; exits 1 and
lists the offending includes if any.
"""
import pathlib
import re
import sys

ORDER = ["physics", "mesh", "discretization", "model", "solvers", "config", "io", "scenes", "sim", "studies", "app"]
BASE = {"errors.hpp", "version.hpp"}
root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")
bad = []
for top in (root / "include" / "ngf", root / "src"):
    for f in sorted(top.rglob("*")):
        if f.suffix not in (".hpp", ".cpp", ".h") or f.parent == top:
            continue
        layer = f.relative_to(top).parts[0]
        if layer not in ORDER:
            bad.append(f"{f}: directory '{layer}' is not a known layer")
            continue
        for n, line in enumerate(f.read_text().splitlines(), 1):
            m = re.match(r'\s*#include\s+"ngf/([^"]+)"', line)
            if not m:
                continue
            target = m.group(1)
            if target in BASE:
                continue
            tlayer = target.split("/")[0]
            if tlayer not in ORDER or ORDER.index(tlayer) > ORDER.index(layer):
                bad.append(f"{f}:{n}: layer '{layer}' includes '{target}'")
checked = sum(1 for top in (root / "include" / "ngf", root / "src") for _ in top.rglob("*.?pp"))
if bad:
    print("layering violations:\n  " + "\n  ".join(bad))
    sys.exit(1)
print(f"layering ok ({checked} files)")
