#!/usr/bin/python3
"""Draws the report of `ngf onset` from DIR/onset.h5.

    scripts/plot_onset.py out/<case>/onset/onset.h5 [-o out.png]

Left: the leading mode of the fluidity equation linearised about g = 0 (linear, max 1).
Middle: its logarithm (the decay of the mode into the stable part of the layer).
Right: the stress ratio that the drive fixes, against mu_s (flow needs mu > mu_s somewhere, and
a positive leading eigenvalue).
"""
import argparse
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read(path):
    with h5py.File(path, "r") as f:
        fields = {k: f["fields"][k][()] for k in f["fields"]}
        x = f["grid"]["centres"][()]
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    return x, fields, attrs


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("h5", help="onset.h5 written by ngf onset")
    ap.add_argument("-o", "--out", default=None, help="PNG to write (default: beside the HDF5 file)")
    a = ap.parse_args()
    x, f, attrs = read(a.h5)
    out = a.out or a.h5.rsplit(".", 1)[0] + ".png"
    coord = attrs.get("coordinate", "x")
    lam = float(attrs.get("lambda_per_t0", np.nan))
    mu_s = float(attrs.get("mu_s", np.nan))
    fig, ax = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    ax[0].plot(x * 1e3, f["mode"])
    ax[0].set_xlabel(f"{coord} (mm)")
    ax[0].set_ylabel("leading mode (max 1)")
    ax[1].plot(x * 1e3, f["log_mode"] / np.log(10.0))
    ax[1].set_xlabel(f"{coord} (mm)")
    ax[1].set_ylabel("log10 of the mode")
    ax[2].plot(x * 1e3, f["mu"], label="mu fixed by the drive")
    ax[2].axhline(mu_s, color="k", ls="--", label="mu_s")
    ax[2].set_xlabel(f"{coord} (mm)")
    ax[2].set_ylabel("stress ratio")
    ax[2].legend()
    crit = attrs.get("critical_value")
    title = f"{attrs.get('case', '')} ({attrs.get('scene', '')}): leading eigenvalue {lam:.4g}/t0"
    if crit is not None:
        title += f"; onset at {attrs.get('parameter', '')} = {float(crit):.6g}"
    fig.suptitle(title)
    for axis in ax:
        axis.grid(alpha=0.3)
    fig.savefig(out, dpi=110)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
