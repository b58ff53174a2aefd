#!/usr/bin/python3
"""Draws the report of `ngf check` from DIR/check_fields.h5.

    scripts/plot_check.py out/<case>/check/check_fields.h5 [-o out.png]

1D: w/w_wall of the three solutions (IDA steady limit, KINSOL, reduced form), g (log), the
differences (KINSOL - reduced, and IDA - KINSOL) and the validity of the linearisation.
2D (split bottom): maps of omega/omega0 (KINSOL, reduced), their difference, the validity map.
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
        grid = {k: f["grid"][k][()] for k in f["grid"]} if "grid" in f else {}
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    return fields, grid, attrs


def plot_1d(fields, grid, attrs, out):
    x = grid["centres"]
    ww = float(attrs.get("w_wall", 1.0))
    coord = attrs.get("coordinate", "x")
    fig, ax = plt.subplots(2, 2, figsize=(10, 7), constrained_layout=True)
    styles = {"ida": ("-", "IDA steady limit"), "kinsol": ("--", "KINSOL (dynamic)"), "reduced": (":", "reduced form")}
    for k, (ls, lab) in styles.items():
        if "w_" + k in fields:
            ax[0, 0].plot(x, fields["w_" + k] / ww, ls, label=lab)
            ax[0, 1].semilogy(x, fields["g_" + k], ls, label=lab)
    if "g_loc" in fields:
        gl = np.where(fields["g_loc"] > 0, fields["g_loc"], np.nan)
        ax[0, 1].semilogy(x, gl, "k-", lw=0.6, alpha=0.5, label="g_loc")
    ax[0, 0].set(xlabel=f"{coord} (m)", ylabel="w / w_wall")
    ax[0, 1].set(xlabel=f"{coord} (m)", ylabel="g (1/s)")
    ax[0, 0].legend()
    ax[0, 1].legend()
    for k, lab in (("dw_forms", "(w_kinsol - w_reduced)/w_wall"), ("dg_forms", "(g_kinsol - g_reduced)/max g"),
                   ("dw_solvers", "(w_ida - w_kinsol)/w_wall"), ("dg_solvers", "(g_ida - g_kinsol)/max g")):
        if k in fields:
            ax[1, 0].plot(x, fields[k], label=lab)
    ax[1, 0].set(xlabel=f"{coord} (m)", ylabel="difference", title="differences")
    ax[1, 0].legend(fontsize=7)
    if "validity" in fields:
        ax[1, 1].semilogy(x, np.maximum(fields["validity"], 1e-17), label="reduced residual / local terms")
    if "validity_gloc" in fields:
        vg = np.where(fields["validity_gloc"] >= 0, fields["validity_gloc"], np.nan)  # -1: mu <= mu_s
        ax[1, 1].semilogy(x, vg, label="|g - g_loc| / g_loc (mu > mu_s)")
    ax[1, 1].axhline(0.1, color="k", lw=0.6, ls="--")
    ax[1, 1].set(xlabel=f"{coord} (m)", ylabel="validity", title="where the linearisation holds (< 0.1)")
    ax[1, 1].legend(fontsize=7)
    fig.suptitle(f"ngf check: {attrs.get('scene', '')}")
    fig.savefig(out, dpi=120)


def plot_2d(fields, grid, attrs, out):
    rf, zf = grid["r_faces"], grid["z_faces"]
    nr, nz = len(rf) - 1, len(zf) - 1
    ww = float(attrs.get("w_wall", 1.0))

    def m(name):
        return np.asarray(fields[name]).reshape(nz, nr)

    panels = []
    if "w_kinsol" in fields:
        panels.append(("omega/omega0, KINSOL (dynamic)", m("w_kinsol") / ww, "viridis", None))
    if "w_reduced" in fields:
        panels.append(("omega/omega0, reduced form", m("w_reduced") / ww, "viridis", None))
    if "dw_forms" in fields:
        d = m("dw_forms")
        v = np.nanmax(np.abs(d)) or 1.0
        panels.append(("(omega_kinsol - omega_reduced)/omega0", d, "RdBu_r", (-v, v)))
    if "validity" in fields:
        panels.append(("log10 validity (reduced residual / local terms)",
                       np.log10(np.maximum(m("validity"), 1e-17)), "magma", (-6, 1)))
    fig, axs = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.8), constrained_layout=True, squeeze=False)
    for ax, (title, data, cmap, lim) in zip(axs[0], panels):
        kw = {} if lim is None else {"vmin": lim[0], "vmax": lim[1]}
        pc = ax.pcolormesh(rf * 1e3, zf * 1e3, data, cmap=cmap, shading="flat", **kw)
        if "validity" in title:
            ax.contour(0.5 * (rf[1:] + rf[:-1]) * 1e3, 0.5 * (zf[1:] + zf[:-1]) * 1e3, data, levels=[-1], colors="w")
        fig.colorbar(pc, ax=ax)
        ax.set(title=title, xlabel="r (mm)", ylabel="z (mm)")
        ax.title.set_fontsize(8)
        ax.set_aspect("equal")
    fig.savefig(out, dpi=120)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file")
    p.add_argument("-o", "--out", help="PNG file (default: beside the input, check.png)")
    a = p.parse_args()
    fields, grid, attrs = read(a.file)
    out = a.out or a.file.rsplit("/", 1)[0] + "/check.png" if "/" in a.file else (a.out or "check.png")
    if "r_faces" in grid and "z_faces" in grid:
        plot_2d(fields, grid, attrs, out)
    else:
        plot_1d(fields, grid, attrs, out)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
