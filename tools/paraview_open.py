"""Open an slmsim run in ParaView as spheres of their true size, coloured by temperature.

    pvpython tools/paraview_open.py out/default               # opens a window (Interact)
    pvpython tools/paraview_open.py out/default --screenshot bed.png
    paraview --script=tools/paraview_open.py                  # the GUI; the run folder from SLMSIM_RUN

The folder's particles.pvd (DEM kinds) or points.pvd (OTM kinds) is loaded with the "Point
Gaussian" representation. ParaView's defaults (UseScaleFunction = 1, GaussianRadius = 0.05 of the
data range scaled through a transfer function) draw the 60 µm particles as nothing visible, so the
settings below are what make the view work:

    Representation  Point Gaussian
    ScaleByArray    on, scale array "radius" (POINTS)
    UseScaleFunction 0      (the radius is used as it is, in m)
    GaussianRadius  1       (a factor on the scale array)

OTM point clouds have no radius array: there the Gaussian radius is half the point spacing,
estimated from the "volume" array (V^(1/3) / 2). Uses only paraview.simple (ParaView 5.9 or later).
"""
import os
import sys

from paraview.simple import (ColorBy, GetActiveViewOrCreate, OpenDataFile, Render, ResetCamera, SaveScreenshot,
                             Show)


def run_folder(argv):
    args = [a for a in argv[1:] if a and not a.startswith("--") and os.path.isdir(a)]
    if args:
        return args[0]
    return os.environ.get("SLMSIM_RUN", "out/default")


def open_run(folder):
    for name in ("particles.pvd", "points.pvd"):
        path = os.path.join(folder, name)
        if os.path.exists(path):
            break
    else:
        raise SystemExit(f"{folder}: no particles.pvd or points.pvd (absorptivity runs write bed_absorbed.vtu)")
    reader = OpenDataFile(path)
    reader.UpdatePipeline()
    view = GetActiveViewOrCreate("RenderView")
    display = Show(reader, view)
    display.SetRepresentationType("Point Gaussian")
    arrays = reader.PointData.keys()
    if "radius" in arrays:
        display.ScaleByArray = 1
        display.SetScaleArray = ["POINTS", "radius"]
        display.UseScaleFunction = 0
        display.GaussianRadius = 1.0
    elif "volume" in arrays:
        v_max = reader.PointData["volume"].GetRange()[1]
        display.ScaleByArray = 0
        display.GaussianRadius = 0.5 * v_max ** (1.0 / 3.0)
    if "temperature" in arrays:
        ColorBy(display, ("POINTS", "temperature"))
        display.RescaleTransferFunctionToDataRange(True, False)
        display.SetScalarBarVisibility(view, True)
    ResetCamera(view)
    Render(view)
    return view


def main(argv):
    view = open_run(run_folder(argv))
    if "--screenshot" in argv:
        i = argv.index("--screenshot")
        SaveScreenshot(argv[i + 1] if i + 1 < len(argv) else "slmsim_view.png", view, ImageResolution=[1200, 900])
    elif "--no-window" not in argv:
        try:
            from paraview.simple import Interact
            Interact(view)
        except Exception:  # inside the GUI there is nothing to interact with: the view is there already
            pass


if __name__ == "__main__":
    main(sys.argv)
