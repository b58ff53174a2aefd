#!/usr/bin/python3
"""Mutation fuzzer for ngf (issue 10): mutated shipped cases through `ngf run`, `ngf describe`
and `ngf check`, each in its own temporary directory with a timeout and a memory bound.

Each run takes one shipped case (cases/*.toml, the series cases included), makes it cheap (grids
of 40 cells in 1D and 24 x 12 in the split-bottom cell, series cut to two members) and applies
one mutation family:
  structural: deep nesting of arrays, inline tables, table headers and dotted keys; long
    strings, keys and names; huge, tiny and malformed number literals; nan/inf; wrong types;
    duplicated, removed and unknown keys and tables; truncation; random bytes; long series and
    lists; sizes beyond the limits (grid.n/nr/nz, solver.n_out, ...); `--set` arguments with
    newlines, in the wrong place or malformed; case paths that are not regular files (a
    directory, a FIFO, /dev/null, /proc/self/mem, a symlink loop, an empty or missing file);
  value: one to three keys of the case set to extremes, boundary values, sign flips, scaled by
    1e+-6, nan/inf, other choices or other types, in the file or through `--set`.
Grid sizes stay capped unless the mutation is about size: then ngf should refuse the run at load,
fast.

A finding is: a crash (signal), exit 4 (internal error), a sanitizer report on stderr
(AddressSanitizer, LeakSanitizer, "runtime error:") or exit 99, a timeout (--timeout, default
60 s; `describe` 5 s), an exit code the command does not have (run: 0, 2, 3; describe: 0, 2;
check: 0, 1, 2, 3), exit 0 whose summary.json (series.json; check.json, also after exit 1) is
missing or holds a non-finite number (ngf writes those as null: a null outside band_fit/dome;
after exit 1 of a check nulls are the stages that failed), exit 2/3 without a message on
stderr, memory beyond --mem-mb (RLIMIT_AS, or ASan's rss/allocation limits under a sanitizer
build; an exceeded limit shows as bad_alloc, exit 4), results left in the output directory beside
an error, or files written outside --out (in the working directory).

Writes OUT/fuzz.csv (every run) and, per finding, OUT/findings/<run>_<kind>/ with the mutated
case file, the command line (cmd.txt, runnable from the repository root), stderr and info.json;
prints a summary. Exit status 1 on any finding, 0 otherwise, 2 for bad usage. Runs are
deterministic per seed (run i draws from its own generator), whatever --jobs.

Standard library only; run with /usr/bin/python3.

    scripts/fuzz.py [--ngf build/ngf] [--runs 10000] [--seed 1] [--jobs NPROC] [--out /tmp/ngf-fuzz]
                    [--timeout 60] [--describe-timeout 5] [--commands run,describe,check]
                    [--mem-mb 4096] [--minimize] [-v]
"""

import argparse
import concurrent.futures
import csv
import glob
import json
import math
import os
import random
import re
import resource
import shutil
import signal
import subprocess
import sys
import threading
import time
import tomllib

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = os.path.join(REPO, "cases")

SANITIZER_MARKERS = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:")
# JSON null is a value only in these entries (a band fit that failed, a dome that reaches the top;
# series.json flattens them into its member rows)
NULL_OK = ("band_fit", "dome", "/A0", "/R_c_m", "/delta_m", "/fit_rms")
EXITS = {"run": (0, 2, 3), "describe": (0, 2), "check": (0, 1, 2, 3)}
COMMAND_WEIGHTS = {"run": 62, "describe": 28, "check": 10}  # a check costs ten runs

# choices of the string keys (README), for "another valid choice" mutations
CHOICES = {
    "case.scene": ["planar_shear", "annular", "chute", "split_bottom"],
    "case.mode": ["steady", "transient", "transient-to-steady"],
    "case.form": ["dynamic", "reduced"],
    "material.preset": ["hydrogel", "glass_beads"],
    "drive.kind": ["speed", "stress", "torque"],
    "fluidity.bc_lo": ["zero_flux", "value"], "fluidity.bc_hi": ["zero_flux", "value"],
    "grid.cluster": ["none", "low", "high", "both"],
    "initial.kind": ["auto", "estimate", "uniform"],
    "solver.reduced_start": ["dynamic", "estimate"],
    "solver.steady_method": ["auto", "newton", "ptc"],
    "geometry.split_profile": ["linear", "smooth"],
}
CHEAP = {"grid.n": 40, "grid.nr": 24, "grid.nz": 12}
SIZE_KEYS = ("grid.n", "grid.nr", "grid.nz")
BIG_INTS = [1000001, 2 ** 31 - 1, 2 ** 31, 2 ** 32, 2 ** 32 + 4, 4294967300, 2 ** 62, 2 ** 63 - 1]
INT_EDGES = [-(2 ** 63), -(2 ** 31) - 1, -(2 ** 31), -1, 0, 1, 2, 3, 4, 5]
NUMBER_LITERALS = ["0", "-0", "+0.0", "1e308", "1.7976931348623157e308", "1e309", "-1e309", "5e-324",
                   "1e-400", "2.2250738585072014e-308", "9223372036854775807", "9223372036854775808",
                   "-9223372036854775809", "4294967300", "0x7fffffff", "0xffffffffffffffff", "0o777",
                   "0b1010", "1_000", "1__0", "01", "1.", ".5", "1e", "1e+", "+1", "++1", "1.2.3",
                   "9" * 400, "0." + "0" * 400 + "1", "1" + "0" * 400 + ".0", "-9" * 2]
NONFINITE = ["nan", "+nan", "-nan", "inf", "+inf", "-inf"]
WRONG_TYPES = ['"1"', '"auto"', '""', "true", "false", "[]", "[1, 2]", '["a"]', "{}", "{ a = 1 }",
               "1979-05-27T07:32:00Z", "07:32:00", "1979-05-27", "'literal'", '"""multi\nline"""',
               "[[1]]", "[1, \"a\"]", "3", "3.0"]
NAME_VALUES = ["", ".", "..", ".hidden", "a/b", "../escape", "/abs", "a b", "a\\\\b", "tab\\tname",
               "nl\\nname", "nul\\u0000name", "\\u00fc\\u00f1\\u00ee", "\\U0001F600", "x" * 255, "x" * 256,
               "x" * 4096, "x" * 100000, "-leading-dash", "CON", "a:b", "a*b?", "'quote'", "semi;colon"]
SET_INJECTIONS = [
    "case.name=\"a\nb\"", "case.name=a\nb", "grid.n=40\ngrid.n=50", "grid.n=40\n[bogus]\nx=1",
    "solver.rtol=1e-6\n", "solver.rtol=\n1e-6", "output.dir=\"/tmp\"\ncase.name=\"x\"", "material.mu_s=0.2 # note",
    "material.mu_s=0.2=3", "=1", "grid.n", "grid.n=", " grid.n = 40 ", "grid..n=4", ".grid.n=4", "grid.n.x=4",
    "GRID.N=40", "grid.n=4O", "material.mu_s=[0.1", "case.mode=\"steady\\u0000transient\"", "solver.n_out=1e9",
    "output.probes=[" + ",".join(["0.01"] * 10000) + "]", "series.values=[" + "[" * 5000 + "]" * 5000 + "]",
    "case.name=" + "n" * 100000, "material.mu_s=\"\\u0000\"", "solver.t_end=1e309", "grid.nr=4294967300",
]


# ----------------------------------------------------------------------------- case texts
class Case:
    """A shipped case: its text, the parsed table and the (section.key, line index) of every key."""

    def __init__(self, path):
        self.path = path
        self.name = os.path.basename(path)
        with open(path, "rb") as f:
            self.raw = f.read()
        self.text = cheapen(self.raw.decode("utf-8"))
        self.table = tomllib.loads(self.text)
        self.scene = self.table.get("case", {}).get("scene", "")
        self.keys = key_lines(self.text)


KEY_RE = re.compile(r"^\s*([A-Za-z0-9_]+)\s*=\s*(.*?)\s*$")
HEADER_RE = re.compile(r"^\s*\[([A-Za-z0-9_.]+)\]\s*(#.*)?$")


def key_lines(text):
    """[(section.key, line index)] of the key lines (not comments) of a case text."""
    out, section = [], ""
    for i, line in enumerate(text.split("\n")):
        if line.lstrip().startswith("#"):
            continue
        m = HEADER_RE.match(line)
        if m:
            section = m.group(1)
            continue
        m = KEY_RE.match(line)
        if m and section:
            out.append(("%s.%s" % (section, m.group(1)), i))
    return out


def set_line(text, full_key, value_text):
    """The text with the value of one key replaced (the key appended to its section if absent)."""
    lines = text.split("\n")
    for key, i in key_lines(text):
        if key == full_key:
            lines[i] = "%s = %s" % (full_key.split(".", 1)[1], value_text)
            return "\n".join(lines)
    section, name = full_key.split(".", 1)
    for i, line in enumerate(lines):
        m = HEADER_RE.match(line)
        if m and m.group(1) == section:
            lines.insert(i + 1, "%s = %s" % (name, value_text))
            return "\n".join(lines)
    return text + "\n[%s]\n%s = %s\n" % (section, name, value_text)


def cheapen(text):
    """Grids capped (CHEAP) and series cut to two members, so that a mutated run costs little."""
    table = tomllib.loads(text)
    for key, cap in CHEAP.items():
        sec, name = key.split(".")
        v = table.get(sec, {}).get(name)
        if isinstance(v, int) and v > cap:
            text = set_line(text, key, str(cap))
    vals = table.get("series", {}).get("values")
    if isinstance(vals, list) and len(vals) > 2:
        text = set_line(text, "series.values", "[%s]" % ", ".join(toml_num(v) for v in vals[:2]))
    return text


def toml_num(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(float(v))


def toml_str(s):
    return '"%s"' % s.replace("\\", "\\\\").replace('"', '\\"')


# ----------------------------------------------------------------------------- the mutator
class Mutant:
    """What one run executes: the case text (bytes, or a special path), extra arguments, and a
    description."""

    def __init__(self, case, family):
        self.case = case
        self.family = family
        self.data = case.text.encode("utf-8")
        self.special = None  # "dir", "fifo", "/dev/null", ... instead of a file with self.data
        self.sets = []
        self.set_first = False  # `ngf CMD --set k=v CASE`: the case path after the --set list
        self.desc = []


def pick_key(rng, case, exclude=()):
    keys = [k for k, _ in case.keys if k not in exclude]
    return rng.choice(keys) if keys else "case.name"


def nested(rng, kind, depth):
    if kind == "array":
        return "[" * depth + "]" * depth
    if kind == "array1":
        return "[" * depth + "1" + "]" * depth
    return "{ a = " * depth + "1" + " }" * depth


def m_deep(rng, m):
    depth = rng.choice([64, 1000, 10000, 31000, 100000])
    kind = rng.choice(["array", "array1", "inline_table", "header", "dotted_key", "dotted_header"])
    key = pick_key(rng, m.case)
    text = m.case.text
    if kind in ("array", "array1", "inline_table"):
        text = set_line(text, key, nested(rng, kind, depth))
    elif kind == "header":
        text += "\n[" + ".".join(["a"] * depth) + "]\nx = 1\n"
    elif kind == "dotted_header":
        text += "\n[[" + ".".join(["t"] * depth) + "]]\n"
    else:
        text += "\n[case]\n" + ".".join(["k"] * depth) + " = 1\n" if rng.random() < 0.5 else \
            "\n" + ".".join(["k"] * depth) + " = 1\n"
    m.data = text.encode()
    m.desc.append("%s depth %d%s" % (kind, depth, " at " + key if kind in ("array", "array1", "inline_table")
                                     else ""))


def m_long_string(rng, m):
    n = rng.choice([256, 4096, 65536, 1000000])
    key = rng.choice(["case.name", "output.dir", "series.key", "material.preset", "case.mode",
                      pick_key(rng, m.case)])
    if key == "case.name" and rng.random() < 0.6:
        v = rng.choice(NAME_VALUES)
        m.desc.append("case.name = %r" % v[:40])
    else:
        v = rng.choice(["x", "\\u00e9", "/", "a/", "\\\\"]) * n
        m.desc.append("%s = %d-char string" % (key, n))
    m.data = set_line(m.case.text, key, '"%s"' % v).encode()


def m_long_key(rng, m):
    n = rng.choice([256, 65536, 1000000])
    sec = rng.choice(["case", "grid", "solver", "x" * n])
    m.data = (m.case.text + "\n[%s]\n%s = 1\n" % (sec, "k" * n)).encode()
    m.desc.append("key of %d chars in [%s]" % (n, sec[:20]))


def m_literal(rng, m, pool, what):
    key = pick_key(rng, m.case)
    lit = rng.choice(pool)
    m.data = set_line(m.case.text, key, lit).encode()
    m.desc.append("%s %s = %s" % (what, key, lit[:40]))


def m_dup_remove(rng, m):
    lines = m.case.text.split("\n")
    kind = rng.choice(["dup_key", "dup_table", "remove_key", "remove_table", "unknown_key", "unknown_table",
                       "key_outside", "array_of_tables"])
    keys = m.case.keys
    key, i = rng.choice(keys)
    sec = key.split(".")[0]
    if kind == "dup_key":
        lines.insert(i + 1, lines[i] if rng.random() < 0.5 else lines[i].split("=")[0] + "= 1")
    elif kind == "dup_table":
        lines.append("[%s]" % sec)
        if rng.random() < 0.5:
            lines.append(lines[i])
    elif kind == "remove_key":
        del lines[i]
    elif kind == "remove_table":
        lines = remove_section(lines, sec)
    elif kind == "unknown_key":
        lines.insert(i + 1, rng.choice(["bogus = 1", "mu_sx = 0.2", "n2 = 3", "Scene = \"x\"", "\"quoted key\" = 1",
                                        "'' = 1", "\"\" = 2", "\"a.b\" = 1"]))
    elif kind == "unknown_table":
        lines.append(rng.choice(["[nonsense]", "[grid.sub]", "[case.extra]\nx = 1", "[\"\"]", "[material.mu_s]"]))
    elif kind == "key_outside":
        lines.insert(0, rng.choice(["n = 40", "scene = \"chute\"", "grid = 3", "case = 3"]))
    else:
        lines.append("[[%s]]\nx = 1" % sec)
    m.data = "\n".join(lines).encode()
    m.desc.append("%s %s" % (kind, key if "key" in kind else sec))


def remove_section(lines, sec):
    out, skip = [], False
    for line in lines:
        h = HEADER_RE.match(line)
        if h:
            skip = h.group(1) == sec
        if not skip:
            out.append(line)
    return out


def m_truncate(rng, m):
    n = rng.randrange(len(m.data))
    m.data = m.data[:n]
    m.desc.append("truncated at byte %d of %d" % (n, len(m.case.text)))


def m_bytes(rng, m):
    data = bytearray(m.data)
    k = rng.choice([1, 1, 2, 8, 64])
    how = rng.choice(["insert", "overwrite", "delete", "special"])
    for _ in range(k):
        p = rng.randrange(len(data) + 1)
        if how == "special":
            b = rng.choice([b"\x00", b"\xff", b"\xc3\x28", b"\xed\xa0\x80", b"\xf4\x90\x80\x80", b"\r", b"\x1b[2J",
                            b"\xef\xbb\xbf", b"\x7f", b"\t", b"\x0b", b"\x0c"])
            data[p:p] = b
        elif how == "insert":
            data[p:p] = bytes([rng.randrange(256)])
        elif how == "overwrite" and p < len(data):
            data[p] = rng.randrange(256)
        elif how == "delete" and p < len(data):
            del data[p]
    m.data = bytes(data)
    m.desc.append("%s %d random byte(s)" % (how, k))


def scene_numeric_key(rng, case):
    """A numeric key of the case's scene, for a series over it."""
    cand = [k for k, _ in case.keys if not k.startswith(("series.", "case.", "check.", "grid.", "output."))
            and isinstance(lookup(case.table, k), (int, float)) and not isinstance(lookup(case.table, k), bool)]
    return rng.choice(cand) if cand else "material.t0"


def lookup(table, key):
    sec, name = key.split(".", 1)
    return table.get(sec, {}).get(name)


def m_long_list(rng, m):
    n = rng.choice([1000, 10000, 100000])
    text = m.case.text
    what = rng.choice(["series", "series", "probes", "output_times", "series_dup"])
    if what.startswith("series"):
        key = scene_numeric_key(rng, m.case)
        base = lookup(m.case.table, key) or 1.0
        vals = [base * (1.0 + 1e-9 * j) for j in range(n)] if what == "series" else [base] * n
        text = set_line(text, "series.key", toml_str(key))
        text = set_line(text, "series.values", "[%s]" % ", ".join(repr(float(v)) for v in vals))
        if what == "series":  # a valid series of n members: only describe is bounded in time
            m.command = "describe"
        m.desc.append("series over %s with %d values%s" % (key, n, " (all equal)" if what == "series_dup" else ""))
    elif what == "probes":
        text = set_line(text, "output.probes", "[%s]" % ", ".join(["0.5"] * n))
        m.desc.append("output.probes with %d values" % n)
    else:
        text = set_line(text, "solver.output_times", "[%s]" % ", ".join(repr(1e-3 * (j + 1)) for j in range(n)))
        m.desc.append("solver.output_times with %d values" % n)
    m.data = text.encode()


def m_size(rng, m):
    two_d = m.case.scene == "split_bottom"
    key = rng.choice(["grid.nr", "grid.nz", "grid.nr+nz"] if two_d else ["grid.n"])
    key = rng.choice([key, key, "solver.n_out", "solver.max_steps", "solver.max_iters"])
    v = rng.choice(BIG_INTS)
    text = m.case.text
    if key == "grid.nr+nz":
        w = rng.choice([1001, 2 ** 16, 2 ** 31 - 1, 3037000500, v])
        text = set_line(set_line(text, "grid.nr", str(w)), "grid.nz", str(w))
        m.desc.append("grid.nr = grid.nz = %d" % w)
    elif key == "solver.n_out" and rng.random() < 0.3:
        text = set_line(text, key, rng.choice(["1e9", "1e18", "1.5", "100001"]))
        m.desc.append("solver.n_out as a float/just over")
    else:
        text = set_line(text, key, str(v))
        m.desc.append("%s = %d" % (key, v))
    m.data = text.encode()
    if m.command == "describe" and not two_d and rng.random() < 0.3:
        m.data = set_line(m.case.text, "grid.n", "1000000").encode()
        m.desc[-1] = "grid.n = 1000000 (describe: the limit, must finish in time)"


def m_set(rng, m):
    kind = rng.choice(["inject", "inject", "order", "value"])
    if kind == "inject":
        s = rng.choice(SET_INJECTIONS)
        m.sets.append(s)
        m.desc.append("--set %r" % s[:60])
    elif kind == "order":
        m.sets.append("grid.n=40" if m.case.scene != "split_bottom" else "grid.nr=24")
        m.set_first = True
        m.desc.append("--set before the case path")
    else:
        key = pick_key(rng, m.case)
        vt = value_text(rng, m.case, key)
        m.sets.append("%s=%s" % (key, vt))
        m.desc.append("--set %s=%s" % (key, vt[:40]))


SPECIALS = ["dir", "fifo", "/dev/null", "/proc/self/mem", "/dev/zero", "missing", "empty", "symlink_loop",
            "no_extension", "/proc/self/status", "unreadable_name\nnl.toml"]


def m_special(rng, m):
    m.special = rng.choice(SPECIALS)
    m.desc.append("case path: %s" % m.special.replace("\n", "\\n"))


def value_text(rng, case, key):
    """A mutated value (TOML text) for one key, by its current type."""
    v = lookup(case.table, key)
    r = rng.random()
    if key in CHOICES and r < 0.5:
        return toml_str(rng.choice(CHOICES[key] + ["", "Steady", "auto", "none "]))
    if isinstance(v, bool):
        return rng.choice(["true", "false", "1", '"true"', "nan"])
    if key in SIZE_KEYS and isinstance(v, int):
        # capped: small, boundary, or so big that ngf must refuse it
        return str(rng.choice(INT_EDGES + [CHEAP[key], CHEAP[key] // 2] + BIG_INTS))
    if isinstance(v, int):
        return str(rng.choice(INT_EDGES + [v, -v, v + 1, v - 1, min(v * 10, 100000), 100000, 100001] +
                              [2 ** 31, 2 ** 63 - 1]))
    if isinstance(v, float) or v == "auto":
        return number_text(rng, v if isinstance(v, float) else 1.0)
    if isinstance(v, list):
        return rng.choice(["[]", "[nan]", "[inf]", "[-1]", "[0, 0]", "[1e300]", "[1, 0.5]", "[[1]]", '["a"]',
                           "[5e-324]", "[%s]" % ", ".join(["0.01"] * rng.choice([3, 1000]))])
    if isinstance(v, str):
        return rng.choice(['""', '"auto"', "1", toml_str("x" * 300), '"a\\nb"', '"\\u00fc"', toml_str(v + " ")])
    return rng.choice(WRONG_TYPES)


def number_text(rng, v):
    r = rng.random()
    if r < 0.15:
        return rng.choice(NONFINITE)
    if r < 0.45:
        return toml_num(rng.choice([0.0, -0.0, -1.0, 1.0, 2.0, 3.0, 0.5, 20.0, 20.000001, 10.0, 90.0, 89.999999,
                                    1e-3, 1e-12, 1e6, 1e300, -1e300, 1e-300, 5e-324, 1.7976931348623157e308]))
    if r < 0.6:
        return toml_num(-v)
    if r < 0.85:
        return toml_num(v * rng.choice([1e6, 1e-6, 10.0, 0.1, 1 + 1e-12, 1 - 1e-12, 2.0, 0.5]))
    return rng.choice(WRONG_TYPES)


def m_value(rng, m):
    n = rng.choice([1, 1, 1, 2, 3])
    text = m.case.text
    via_set = rng.random() < 0.3
    for _ in range(n):
        key = pick_key(rng, m.case, exclude=("case.scene",) if rng.random() < 0.8 else ())
        vt = value_text(rng, m.case, key)
        if via_set:
            m.sets.append("%s=%s" % (key, vt))
        else:
            text = set_line(text, key, vt)
        m.desc.append("%s%s = %s" % ("--set " if via_set else "", key, vt[:40]))
    m.data = text.encode()


FAMILIES = [  # (name, weight, function)
    ("deep", 5, m_deep), ("long_string", 5, m_long_string), ("long_key", 2, m_long_key),
    ("number_literal", 6, lambda r, m: m_literal(r, m, NUMBER_LITERALS, "literal")),
    ("nonfinite", 6, lambda r, m: m_literal(r, m, NONFINITE, "non-finite")),
    ("wrong_type", 5, lambda r, m: m_literal(r, m, WRONG_TYPES, "type")),
    ("dup_remove", 8, m_dup_remove), ("truncate", 3, m_truncate), ("bytes", 4, m_bytes),
    ("long_list", 2, m_long_list), ("size", 4, m_size), ("set", 6, m_set), ("special_path", 1, m_special),
    ("value", 43, m_value),
]


def make_mutant(seed, i, cases, commands):
    rng = random.Random("ngf-fuzz/%d/%d" % (seed, i))
    case = rng.choice(cases)
    cmds = [c for c in COMMAND_WEIGHTS if c in commands]
    fam = rng.choices(FAMILIES, weights=[f[1] for f in FAMILIES])[0]
    m = Mutant(case, fam[0])
    m.command = rng.choices(cmds, weights=[COMMAND_WEIGHTS[c] for c in cmds])[0]
    if fam[0] == "special_path" and "describe" in cmds and rng.random() < 0.7:
        m.command = "describe"  # a FIFO blocks until the timeout: the short one
    fam[2](rng, m)
    return m


# ----------------------------------------------------------------------------- running
def is_sanitized(ngf):
    with open(ngf, "rb") as f:
        return b"__asan_init" in f.read()


def make_env(args):
    env = dict(os.environ)
    if args.sanitized:
        lim = "hard_rss_limit_mb=%d:max_allocation_size_mb=%d:allocator_may_return_null=1" % (args.mem_mb,
                                                                                                args.mem_mb)
        env["ASAN_OPTIONS"] = lim + (":" + env["ASAN_OPTIONS"] if env.get("ASAN_OPTIONS") else "")
    return env


def prepare(m, work):
    """Writes the case (or makes the special path) in `work`; returns the case path."""
    os.makedirs(os.path.join(work, "in"))
    path = os.path.join(work, "in", m.case.name)
    sp = m.special
    if sp is None or sp == "no_extension":
        if sp == "no_extension":
            path = path[:-5]
        with open(path, "wb") as f:
            f.write(m.data)
    elif sp == "dir":
        os.makedirs(path)
    elif sp == "fifo":
        os.mkfifo(path)
    elif sp == "empty":
        open(path, "wb").close()
    elif sp == "missing":
        pass
    elif sp == "symlink_loop":
        os.symlink(path + ".b", path)
        os.symlink(path, path + ".b")
    elif sp.startswith("unreadable_name"):
        path = os.path.join(work, "in", sp)
        with open(path, "wb") as f:
            f.write(m.data)
    else:
        path = sp
    return path


def command_line(args, m, path, out):
    cmd = [args.ngf, m.command]
    sets = sum((["--set", s] for s in m.sets), [])
    cmd += (sets + [path]) if m.set_first else ([path] + sets)
    if m.command != "describe":
        cmd += ["--out", out]
    return cmd


def execute(cmd, cwd, env, timeout, mem_mb, sanitized):
    t0 = time.monotonic()
    try:
        p = subprocess.Popen(cmd, cwd=cwd, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, start_new_session=True)
    except OSError as e:  # e.g. an argument beyond the kernel's limit: ngf never ran
        return "not_started", "", "fuzz: could not start ngf: %s" % e, 0.0
    if not sanitized:  # ASan reserves terabytes of address space: it gets its own limits (make_env)
        try:  # set right after the start (preexec_fn is unsafe with the worker threads)
            lim = mem_mb * 1024 * 1024
            resource.prlimit(p.pid, resource.RLIMIT_AS, (lim, lim))
        except (ProcessLookupError, OSError):
            pass
    try:
        out, err = p.communicate(timeout=timeout)
        rc = p.returncode
    except subprocess.TimeoutExpired:
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        out, err = p.communicate()
        rc = "timeout"
    return rc, out.decode("utf-8", "replace"), err.decode("utf-8", "replace"), time.monotonic() - t0


def nonfinite_paths(x, path=""):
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
    elif isinstance(x, float) and not math.isfinite(x):
        bad.append("%s = %r" % (path, x))
    return bad


def json_problems(path, what, finite=True):
    if not os.path.isfile(path):
        return ["%s missing" % what]
    try:
        with open(path, "rb") as f:
            j = json.loads(f.read().decode("utf-8"), parse_constant=float)
    except Exception as e:  # noqa: BLE001
        return ["%s does not parse: %s" % (what, e)]
    bad = nonfinite_paths(j) if finite else []
    return ["%s holds a non-finite value: %s" % (what, ", ".join(bad[:3]))] if bad else []


def result_files(out):
    """Files under the output directory other than the error record (error.json and, beside it,
    the resolved case of the failed run) and lock files."""
    left = []
    for root, _, files in os.walk(out):
        for f in files:
            rel = os.path.relpath(os.path.join(root, f), out)
            record = rel == "error.json" or (os.sep not in rel and rel.endswith(".resolved.toml"))
            if not record and not f.endswith(".lock") and f != "lock":
                left.append(rel)
    return sorted(left)


def judge(m, rc, stdout, stderr, out, cwd, timeout):
    """[(kind, detail)] of the findings of one run (empty: fine)."""
    if rc == "not_started":
        return []
    f = []
    rep = next((l for l in stderr.splitlines() if any(s in l for s in SANITIZER_MARKERS)), None)
    if rep or rc == 99:
        summ = [l for l in stderr.splitlines() if l.startswith("SUMMARY:")]
        f.append(("sanitizer", (summ[0] if summ else rep or "exit 99").strip()))
    if rc == "timeout":
        return f + [("timeout", "no exit within %g s" % timeout)]
    if rc < 0:
        f.append(("signal", "killed by signal %d (%s)" % (-rc, signal.Signals(-rc).name)))
    elif rc == 4:
        kind = "memory" if "bad_alloc" in stderr or "out of memory" in stderr.lower() else "internal"
        f.append((kind, first_line(stderr, "internal error")))
    elif rc != 99 and rc not in EXITS[m.command]:
        f.append(("exit_code", "exit %d from %s" % (rc, m.command)))
    if rc in (2, 3):
        word = "input error:" if rc == 2 else "solver error:"
        line = first_line(stderr, word)
        if not line or not line.split(word, 1)[1].strip():
            f.append(("no_message", "exit %d without %r and a message on stderr" % (rc, word)))
    if m.command == "run" and rc == 0:
        name = "series.json" if os.path.isfile(os.path.join(out, "series.json")) else "summary.json"
        f += [("bad_output", p) for p in json_problems(os.path.join(out, name), name)]
    if m.command == "check" and rc in (0, 1):  # a failed check (exit 1) may hold nulls: stages that failed
        f += [("bad_output", p) for p in json_problems(os.path.join(out, "check.json"), "check.json", rc == 0)]
    if m.command == "describe" and rc == 0 and not stdout.strip():
        f.append(("bad_output", "describe exit 0 printed nothing"))
    series_fail = rc == 3 and "member(s) of the series failed" in stderr
    if rc in (2, 3) and m.command != "describe" and not series_fail and os.path.isdir(out):
        left = result_files(out)
        if left:
            f.append(("output_left", "exit %d left %s" % (rc, ", ".join(left[:5]))))
    if os.listdir(cwd):
        f.append(("wrote_outside", "wrote %s in the working directory" % ", ".join(sorted(os.listdir(cwd))[:5])))
    return f


def first_line(text, word):
    return next((l for l in text.splitlines() if word in l), "")


def run_one(args, env, m, i):
    work = os.path.join(args.out, "work", "%05d" % i)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    path = prepare(m, work)
    out, cwd = os.path.join(work, "out"), os.path.join(work, "cwd")
    os.makedirs(cwd)
    cmd = [c.replace("\0", "") for c in command_line(args, m, path, out)]  # no NUL in an argument
    # describe at the largest allowed grid allocates that grid (1e6 cells, about 300 MB: 4.5 s in
    # release on this machine, page faults and zeroing); ASan's allocator makes that 2 to 3 times
    # slower, so a sanitizer build gets three times the describe budget
    timeout = args.describe_timeout * (3.0 if args.sanitized else 1.0) if m.command == "describe" else args.timeout
    rc, stdout, stderr, dt = execute(cmd, cwd, env, timeout, args.mem_mb, args.sanitized)
    found = judge(m, rc, stdout, stderr, out, cwd, timeout)
    return {"rc": rc, "stderr": stderr, "time": dt, "findings": found, "cmd": cmd, "path": path, "work": work}


def shq(a):
    if a and all(c.isalnum() or c in "-_./=:+,@%" for c in a):
        return a
    return "'" + a.replace("'", "'\\''") + "'"


def save_finding(args, m, i, res, minimized=None):
    kind = res["findings"][0][0]
    d = os.path.join(args.out, "findings", "%05d_%s" % (i, kind))
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    case_arg = res["path"]
    if m.special is None or m.special in ("no_extension", "empty") or m.special.startswith("unreadable"):
        saved = os.path.join(d, os.path.basename(res["path"]))
        shutil.copyfile(res["path"], saved)
        case_arg = saved
    elif m.special in ("dir", "fifo", "missing", "symlink_loop"):
        case_arg = "<%s at %s>" % (m.special, res["path"])
    cmd = [c if c != res["path"] else case_arg for c in res["cmd"]]
    cmd = [os.path.relpath(c, REPO) if c == args.ngf else c for c in cmd]
    if "--out" in cmd:
        cmd[cmd.index("--out") + 1] = "/tmp/ngf-fuzz-repro"
    with open(os.path.join(d, "cmd.txt"), "w") as f:
        f.write(" ".join(shq(c) for c in cmd) + "\n")
    with open(os.path.join(d, "stderr.txt"), "w") as f:
        f.write(res["stderr"])
    info = {"run": i, "seed": args.seed, "case": m.case.name, "command": m.command, "family": m.family,
            "mutation": "; ".join(m.desc), "exit": res["rc"], "time_s": round(res["time"], 3),
            "findings": [{"kind": k, "detail": v} for k, v in res["findings"]]}
    if minimized:
        info["minimized"] = minimized
        with open(os.path.join(d, "minimized_" + m.case.name), "wb") as f:
            f.write(minimized["data"].encode("latin-1"))
        del info["minimized"]["data"]
    with open(os.path.join(d, "info.json"), "w") as f:
        json.dump(info, f, indent=2)
    return d


def minimize(args, env, m, i, kind):
    """Shrinks the case text of a finding line by line (chunks halving), keeping its first kind."""
    lines = m.data.split(b"\n")
    budget = [120]

    def still(candidate):
        if budget[0] <= 0:
            return False
        budget[0] -= 1
        t = Mutant(m.case, m.family)
        t.command, t.sets, t.set_first, t.data = m.command, m.sets, m.set_first, b"\n".join(candidate)
        r = run_one(args, env, t, 90000 + i)
        shutil.rmtree(r["work"], ignore_errors=True)
        return any(k == kind for k, _ in r["findings"])

    chunk = max(1, len(lines) // 2)
    while chunk >= 1 and budget[0] > 0:
        j, changed = 0, False
        while j < len(lines) and budget[0] > 0:
            cand = lines[:j] + lines[j + chunk:]
            if cand and still(cand):
                lines, changed = cand, True
            else:
                j += chunk
        if not changed:
            chunk //= 2
    return {"lines": len(lines), "tests": 120 - budget[0], "data": b"\n".join(lines).decode("latin-1")}


# ----------------------------------------------------------------------------- main
def summarize(args, mutants, results, wall):
    fams, outcomes, finds = {}, {}, {}
    for m, r in zip(mutants, results):
        key = "%s exit %s" % (m.command, r["rc"])
        outcomes[key] = outcomes.get(key, 0) + 1
        for k, d in r["findings"][:1]:
            finds.setdefault((k, m.family), []).append((m, r))
        fams[m.family] = fams.get(m.family, 0) + 1
    nf = sum(1 for r in results if r["findings"])
    print("ngf fuzz: %d runs, seed %d, %d jobs, %s%.1f s, %d with findings"
          % (len(results), args.seed, args.jobs, "sanitizer build, " if args.sanitized else "", wall, nf))
    print("  outcomes: " + ", ".join("%s: %d" % kv for kv in sorted(outcomes.items())))
    print("  families: " + ", ".join("%s %d" % kv for kv in sorted(fams.items())))
    slow = sorted(zip(mutants, results), key=lambda mr: -mr[1]["time"])[:5]
    print("  slowest: " + "; ".join("%.1f s %s %s (%s)" % (r["time"], m.command, m.case.name, "; ".join(m.desc)[:60])
                                    for m, r in slow))
    for (k, fam), lst in sorted(finds.items(), key=lambda kv: (-len(kv[1]), kv[0])):
        m, r = lst[0]
        print("  FINDING %-13s x%-4d family %-14s e.g. %s %s: %s" % (k, len(lst), fam, m.command, m.case.name,
                                                                   "; ".join(m.desc)[:100]))
        print("        %s | %s" % (r["findings"][0][1][:160], r.get("saved", "")))
    print("  csv: %s" % os.path.join(args.out, "fuzz.csv"))


def write_csv(args, mutants, results):
    with open(os.path.join(args.out, "fuzz.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "command", "case", "family", "mutation", "exit", "time_s", "findings", "stderr_first_line"])
        for i, (m, r) in enumerate(zip(mutants, results)):
            err = r["stderr"].strip().splitlines()
            w.writerow([i, m.command, m.case.name, m.family, "; ".join(m.desc)[:300], r["rc"], "%.3f" % r["time"],
                        "; ".join("%s: %s" % kv for kv in r["findings"])[:500], (err[0] if err else "")[:300]])


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ngf", default=os.path.join(REPO, "build", "ngf"))
    ap.add_argument("--runs", type=int, default=10000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default="/tmp/ngf-fuzz")
    ap.add_argument("--timeout", type=float, default=60.0, help="per run and check [s]")
    ap.add_argument("--describe-timeout", type=float, default=5.0, help="per describe [s]")
    ap.add_argument("--commands", default="run,describe,check")
    ap.add_argument("--mem-mb", type=int, default=4096, help="address-space bound per run [MB]")
    ap.add_argument("--minimize", action="store_true", help="shrink the case file of each finding (not timeouts)")
    ap.add_argument("--keep", action="store_true", help="keep the work directories of all runs")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args()
    args.commands = [c.strip() for c in args.commands.split(",") if c.strip()]
    bad = [c for c in args.commands if c not in EXITS]
    if bad or not args.commands:
        ap.error("--commands: unknown %s (choose from run, describe, check)" % ", ".join(bad))
    if args.runs < 1 or args.jobs < 1:
        ap.error("--runs and --jobs must be at least 1")
    args.ngf = os.path.abspath(args.ngf)
    if not os.access(args.ngf, os.X_OK):
        ap.error("ngf not found or not executable: %s" % args.ngf)
    args.out = os.path.abspath(args.out)
    return args


class Light:
    """What the summary and the CSV keep of a mutant (its case text is dropped after the run)."""

    def __init__(self, m):
        self.command, self.family, self.desc = m.command, m.family, m.desc
        self.case = m.case


def main():
    args = parse_args()
    args.sanitized = is_sanitized(args.ngf)
    cases = [Case(p) for p in sorted(glob.glob(os.path.join(CASES, "*.toml")))]
    for d in ("work", "findings"):
        shutil.rmtree(os.path.join(args.out, d), ignore_errors=True)
    os.makedirs(os.path.join(args.out, "findings"))
    env = make_env(args)
    mutants, results = [None] * args.runs, [None] * args.runs
    lock, done = threading.Lock(), [0]
    t0 = time.monotonic()

    def task(i):
        m = make_mutant(args.seed, i, cases, args.commands)  # made here: a mutated text can be megabytes
        r = run_one(args, env, m, i)
        if r["findings"]:
            mini = None
            if args.minimize and r["findings"][0][0] != "timeout" and m.special is None:
                mini = minimize(args, env, m, i, r["findings"][0][0])
            r["saved"] = save_finding(args, m, i, r, mini)
        if not args.keep:
            shutil.rmtree(r["work"], ignore_errors=True)
        r["stderr"] = r["stderr"][:20000]
        mutants[i], results[i] = Light(m), r
        with lock:
            done[0] += 1
            if args.verbose:
                print("%05d %-8s exit %-7s %6.2fs %s %s%s" % (i, m.command, r["rc"], r["time"], m.case.name,
                                                           "; ".join(m.desc)[:80],
                                                           "  FINDING " + r["findings"][0][0] if r["findings"] else ""),
                      flush=True)
            elif done[0] % 500 == 0:
                print("fuzz: %d/%d runs, %.0f s" % (done[0], args.runs, time.monotonic() - t0), file=sys.stderr,
                      flush=True)

    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as ex:
        for fut in [ex.submit(task, i) for i in range(args.runs)]:
            fut.result()
    if not args.keep:
        shutil.rmtree(os.path.join(args.out, "work"), ignore_errors=True)
    write_csv(args, mutants, results)
    summarize(args, mutants, results, time.monotonic() - t0)
    return 1 if any(r["findings"] for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
