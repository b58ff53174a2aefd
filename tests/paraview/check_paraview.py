#!/usr/bin/env pvbatch
"""Opens an ngf result's XDMF file in ParaView and checks what each XDMF reader loads against the
HDF5 file: the number of cells, the cell array names, the value ranges of every field and of every
snapshot, the time steps; then renders omega/omega0 (w_norm) on the mesh to a PNG and checks that
the picture is not blank.

Usage:
  xvfb-run -a pvbatch check_paraview.py RESULT [--reference REF.json] [--png OUT.png]
  /usr/bin/python3 check_paraview.py --dump-reference FILE.h5 > REF.json

RESULT is a result directory (holding one <case>.xdmf beside <case>.h5) or the .xdmf file.
The reference values come from the HDF5 file through h5py. pvbatch's Python may lack h5py: then
give --reference (written by --dump-reference under a Python that has it), or let the script run
that Python itself ($NGF_PYTHON, default /usr/bin/python3).
Exit status: 0 when everything matches, 1 on any mismatch (each one printed as "FAIL: ..."),
2 on bad usage or unreadable input.
"""
import argparse
import importlib.util
import json
import os
import subprocess
import sys

READERS = ("XDMFReader", "Xdmf3ReaderS", "Xdmf3ReaderT")
RTOL = 1e-12


def die(msg):
    print("ERROR: " + msg, file=sys.stderr, flush=True)
    sys.exit(2)


# ---------------------------------------------------------------- reference values (h5py)

def dump_reference(h5_path):
    """The values the readers must reproduce, from the HDF5 file of a result."""
    import h5py
    import numpy as np

    def finite_range(a):
        a = np.asarray(a, dtype=float)
        a = a[np.isfinite(a)]
        return [float(a.min()), float(a.max())] if a.size else None

    with h5py.File(h5_path, "r") as f:
        grid = f["grid"]
        if "r_faces" in grid:  # 2D: fields (nz, nr) on the r-z faces
            kind = "2d"
            x, y = np.asarray(grid["r_faces"]), np.asarray(grid["z_faces"])
            cells = (len(x) - 1) * (len(y) - 1)
        else:  # 1D: fields (n), shown as a column along y
            kind = "1d"
            x, y = None, np.asarray(grid["faces"])
            cells = len(y) - 1
        fields = {n: finite_range(d) for n, d in f["fields"].items() if isinstance(d, h5py.Dataset)}
        times, series = [], {}
        if "series" in f and "time" in f["series"]:
            times = [float(t) for t in f["series/time"]]
            for n, d in f["series"].items():
                if isinstance(d, h5py.Dataset) and d.ndim >= 2:
                    series[n] = [finite_range(d[k]) for k in range(d.shape[0])]
    return {"h5": os.path.abspath(h5_path), "kind": kind, "cells": int(cells),
            "x_range": None if x is None else [float(x[0]), float(x[-1])],
            "y_range": [float(y[0]), float(y[-1])],
            "fields": fields, "series": series, "times": times}


def reference_via_python(h5_path):
    """dump_reference, run by a Python with h5py when this one has none."""
    if importlib.util.find_spec("h5py") is not None:
        return dump_reference(h5_path)
    python = os.environ.get("NGF_PYTHON", "/usr/bin/python3")
    try:
        out = subprocess.run([python, os.path.abspath(__file__), "--dump-reference", h5_path],
                             check=True, capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        err = getattr(e, "stderr", "") or ""
        die(f"no h5py here, and '{python} {__file__} --dump-reference' failed: {e} {err}")
    return json.loads(out)


# ---------------------------------------------------------------- checks (pvbatch)

class Checker:
    def __init__(self):
        self.failures = []

    def fail(self, msg):
        self.failures.append(msg)
        print("FAIL: " + msg, flush=True)

    def close(self, what, got, want):
        """got == want to RTOL relative (ranges: pairs; None: no finite value expected)."""
        if want is None:
            return True
        ok = all(abs(g - w) <= RTOL * max(abs(g), abs(w)) + 1e-300 for g, w in zip(got, want))
        if not ok:
            self.fail(f"{what}: {list(got)} != {list(want)} (HDF5)")
        return ok


def leaves(data):
    """The datasets of a reader's output (itself, or the leaves of a composite), in order."""
    if data is None:
        return []
    if data.IsA("vtkDataSet"):
        return [data]
    out = []
    it = data.NewIterator()
    it.InitTraversal()
    while not it.IsDoneWithTraversal():
        d = it.GetCurrentDataObject()
        if d is not None and d.IsA("vtkDataSet"):
            out.append(d)
        it.GoToNextItem()
    return out


def cell_ranges(ds):
    cd = ds.GetCellData()
    return {cd.GetArrayName(i): cd.GetArray(i).GetRange(0) for i in range(cd.GetNumberOfArrays())}


def open_reader(name, xdmf):
    from paraview import simple
    make = getattr(simple, name)
    try:
        return make(FileNames=[xdmf])  # the XDMF Reader (Xdmf2)
    except AttributeError:
        return make(FileName=[xdmf])  # the Xdmf3 readers


def output_at(reader, t):
    reader.UpdatePipeline() if t is None else reader.UpdatePipeline(t)
    # The reader's own output object (pvbatch runs the pipeline in this process): in ParaView 5.11
    # a Fetch() copy of a reader's output that is a single grid held garbage values.
    return reader.GetClientSideObject().GetOutputDataObject(0)


def check_dataset(chk, where, ds, ref, want):
    """One loaded grid: cells, extent, array names, ranges (want: {name: [min, max] or None})."""
    n = ds.GetNumberOfCells()
    if n != ref["cells"]:
        chk.fail(f"{where}: {n} cells, the HDF5 grid has {ref['cells']}")
    b = ds.GetBounds()
    chk.close(f"{where}: y extent", (b[2], b[3]), ref["y_range"])
    if ref["x_range"] is not None:
        chk.close(f"{where}: x extent", (b[0], b[1]), ref["x_range"])
    got = cell_ranges(ds)
    if set(got) != set(want):
        chk.fail(f"{where}: cell arrays {sorted(got)}, HDF5 has {sorted(want)}")
    for name in sorted(set(got) & set(want)):
        chk.close(f"{where}: range of {name}", got[name], want[name])


def pick(datasets, names, other=None):
    """The first dataset but `other` whose cell arrays are exactly `names`, or None."""
    for ds in datasets:
        if ds is not other and set(cell_ranges(ds)) == set(names):
            return ds
    return None


def check_reader(chk, name, xdmf, ref):
    """Everything one reader loads. Returns the dataset holding the final fields (for the picture)."""
    from paraview import simple
    failures_before = len(chk.failures)
    reader = open_reader(name, xdmf)
    tv = reader.TimestepValues
    steps = [float(t) for t in tv] if hasattr(tv, "__len__") else ([] if tv is None else [float(tv)])
    final = None
    if not ref["times"]:
        if steps:
            chk.fail(f"{name}: time steps {steps} for a result without /series/time")
        sets = leaves(output_at(reader, None))
        if len(sets) != 1:
            chk.fail(f"{name}: {len(sets)} grids loaded, expected 1")
        for ds in sets[:1]:
            check_dataset(chk, name, ds, ref, ref["fields"])
            final = ds
    else:
        times = ref["times"]
        if len(steps) != len(times):
            chk.fail(f"{name}: time steps {steps}, /series/time is {times}")
        else:
            chk.close(f"{name}: time steps", steps, times)
        for k, t in enumerate(times):
            sets = leaves(output_at(reader, t))
            where = f"{name} at t = {t:.6g}"
            snap = pick(sets, ref["series"])
            if snap is None:
                chk.fail(f"{where}: no grid with the snapshot arrays {sorted(ref['series'])} "
                         f"(loaded: {[sorted(cell_ranges(d)) for d in sets]})")
            else:
                check_dataset(chk, f"{where}, snapshot {k}", snap, ref,
                              {n: r[k] for n, r in ref["series"].items()})
            last = k == len(times) - 1
            fields = pick(sets, ref["fields"], snap)
            if last:  # the final fields belong to the last output time
                if fields is None:
                    chk.fail(f"{where}: no grid with the final fields {sorted(ref['fields'])}")
                else:
                    check_dataset(chk, f"{where}, final fields", fields, ref, ref["fields"])
                    final = fields
            expected = 2 if last else 1
            if len(sets) != expected:
                chk.fail(f"{where}: {len(sets)} grids loaded, expected {expected}")
    if final is not None:  # keep a copy: the reader's output goes with the reader
        copy = final.NewInstance()
        copy.DeepCopy(final)
        final = copy
    simple.Delete(reader)
    if len(chk.failures) == failures_before:
        what = f"{len(ref['times'])} time steps" if ref["times"] else "steady"
        print(f"ok: {name}: {ref['cells']} cells, {len(ref['fields'])} fields, {what}", flush=True)
    return final


def render(chk, ds, array, png):
    """Renders `array` of the dataset `ds` coloured on the mesh; checks the picture has colours."""
    from paraview import simple
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader
    import numpy as np

    if ds is None or ds.GetCellData().GetArray(array) is None:
        chk.fail(f"no loaded grid holds '{array}' to render")
        return
    source = simple.PVTrivialProducer()
    source.GetClientSideObject().SetOutput(ds)
    view = simple.CreateRenderView()
    view.ViewSize = [800, 500]
    view.OrientationAxesVisibility = 0
    view.Background = [1.0, 1.0, 1.0]
    try:
        view.UseColorPaletteForBackground = 0  # ParaView >= 5.10 takes the palette's otherwise
    except AttributeError:
        pass
    display = simple.Show(source, view)
    simple.ColorBy(display, ("CELLS", array))
    display.RescaleTransferFunctionToDataRange(True, False)
    display.SetScalarBarVisibility(view, True)
    bar = simple.GetScalarBar(simple.GetColorTransferFunction(array), view)
    bar.Title = array
    bar.ComponentTitle = ""
    bar.TitleColor = bar.LabelColor = [0.0, 0.0, 0.0]  # on the white background
    view.ResetCamera()
    view.CameraPosition = [view.CameraFocalPoint[0], view.CameraFocalPoint[1], view.CameraFocalPoint[2] + 1.0]
    view.CameraViewUp = [0, 1, 0]
    view.ResetCamera()
    simple.Render(view)
    if os.path.exists(png):
        os.remove(png)
    simple.SaveScreenshot(png, view, ImageResolution=[800, 500])
    if not os.path.isfile(png) or os.path.getsize(png) == 0:
        chk.fail(f"SaveScreenshot wrote no picture to {png}")
        return
    r = vtkPNGReader()
    r.SetFileName(png)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    px = vtk_to_numpy(img.GetPointData().GetScalars())[:, :3].astype(np.int64).reshape(h, w, 3)
    px = px[:, : int(0.8 * w)].reshape(-1, 3)  # leave out the colour legend at the right
    colours = np.unique(px[:, 0] * 65536 + px[:, 1] * 256 + px[:, 2])
    coloured = np.mean(np.any(np.abs(px - px[0]) > 24, axis=1))  # pixel 0 is a corner: background
    if len(colours) < 16 or coloured < 0.02:  # a 1D column covers about 5 % of the picture
        chk.fail(f"{png} looks blank: {len(colours)} distinct colours, {coloured:.1%} of it off the background")
    else:
        print(f"ok: {png}: {array} rendered, {len(colours)} distinct colours, {coloured:.0%} coloured", flush=True)
    simple.Delete(display)
    simple.Delete(view)
    simple.Delete(source)


def find_files(result):
    if result.endswith(".xdmf"):
        xdmf = result
    else:
        found = sorted(f for f in os.listdir(result) if f.endswith(".xdmf"))
        if len(found) != 1:
            die(f"{result} holds {len(found)} .xdmf files ({found}); give the file")
        xdmf = os.path.join(result, found[0])
    h5 = xdmf[: -len(".xdmf")] + ".h5"
    for f in (xdmf, h5):
        if not os.path.isfile(f):
            die(f"{f} does not exist")
    return os.path.abspath(xdmf), os.path.abspath(h5)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("result", nargs="?", help="result directory or <case>.xdmf")
    ap.add_argument("--reference", help="JSON of the HDF5 values (from --dump-reference)")
    ap.add_argument("--dump-reference", metavar="H5", help="print the reference JSON of H5 and exit")
    ap.add_argument("--png", help="picture to write (default: <case>_w_norm.png beside the .xdmf)")
    ap.add_argument("--readers", default=",".join(READERS), help="comma-separated reader names")
    a = ap.parse_args()

    if a.dump_reference:
        json.dump(dump_reference(a.dump_reference), sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    if not a.result:
        ap.error("give a result directory or .xdmf file")
    xdmf, h5 = find_files(a.result)
    if a.reference:
        with open(a.reference) as f:
            ref = json.load(f)
    else:
        ref = reference_via_python(h5)
    if os.path.abspath(ref["h5"]) != h5:
        die(f"the reference is of {ref['h5']}, not of {h5}")
    print(f"{xdmf}: {ref['kind']}, {ref['cells']} cells, fields {sorted(ref['fields'])}, "
          f"{len(ref['times'])} snapshots of {sorted(ref['series'])}", flush=True)

    chk = Checker()
    final = None
    for name in a.readers.split(","):
        got = check_reader(chk, name.strip(), xdmf, ref)
        if final is None:
            final = got
    png = a.png or xdmf[: -len(".xdmf")] + "_w_norm.png"
    render(chk, final, "w_norm", png)
    if chk.failures:
        print(f"{len(chk.failures)} mismatch(es) for {xdmf}", flush=True)
        return 1
    print(f"all checks passed for {xdmf}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
