#!/usr/bin/env python3
"""Reads a `sieveflow-export vtk` directory back with VTK's own readers and prints what they
read, as JSON, for tools/tests/export.rs to compare with the recording.

    python3 tools/check_vtk.py DIR > read.json

For each .pvd in DIR (fluid.pvd, particles.pvd): each DataSet's timestep (the attribute's
text) and file, and what vtkXMLImageDataReader / vtkXMLPolyDataReader read from that file:
the image's dimensions, origin, spacing and cell arrays; the polydata's points, vertex cells
and point arrays. Floating-point values are given as the integers of their IEEE bits
(float32 or float64, as stored), so the comparison is exact. The VTK wheel has no .pvd
reader, so the collection's XML is parsed here. Exits 1 with a message on anything VTK does
not read (a file a .pvd names that is missing, a reader error).
"""

import json
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
import vtk
from vtkmodules.util.numpy_support import vtk_to_numpy


class ReadError(Exception):
    pass


def fail(msg):
    print(f"check_vtk: {msg}", file=sys.stderr)
    sys.exit(1)


def values(array):
    """(type, components, values as ints: IEEE bits for floats) of a vtkDataArray."""
    a = vtk_to_numpy(array)
    if a.dtype == np.float32:
        bits = a.view(np.uint32)
    elif a.dtype == np.float64:
        bits = a.view(np.uint64)
    else:
        bits = a
    return {
        "type": str(a.dtype),
        "components": array.GetNumberOfComponents(),
        "values": [int(x) for x in bits.ravel()],
    }


def f64_bits(xs):
    return [int(x) for x in np.asarray(xs, dtype=np.float64).view(np.uint64)]


def read(reader_class, path):
    errors = vtk.vtkStringOutputWindow()
    vtk.vtkOutputWindow.SetInstance(errors)
    reader = reader_class()
    reader.SetFileName(path)
    reader.Update()
    if reader.GetErrorCode() != 0 or "ERROR" in errors.GetOutput():
        raise ReadError(f"{path}: {errors.GetOutput().strip() or 'read error'}")
    return reader.GetOutput()


def image(path):
    img = read(vtk.vtkXMLImageDataReader, path)
    cd = img.GetCellData()
    return {
        "dimensions": list(img.GetDimensions()),
        "cells": img.GetNumberOfCells(),
        "origin": f64_bits(img.GetOrigin()),
        "spacing": f64_bits(img.GetSpacing()),
        "arrays": {
            cd.GetArrayName(k): values(cd.GetArray(k)) for k in range(cd.GetNumberOfArrays())
        },
        "point_arrays": img.GetPointData().GetNumberOfArrays(),
    }


def polydata(path):
    poly = read(vtk.vtkXMLPolyDataReader, path)
    n = poly.GetNumberOfPoints()
    verts = poly.GetVerts()
    conn = vtk_to_numpy(verts.GetConnectivityArray()) if n else np.zeros(0)
    offsets = vtk_to_numpy(verts.GetOffsetsArray()) if n else np.zeros(1)
    pd = poly.GetPointData()
    return {
        "points": values(poly.GetPoints().GetData()) if n else None,
        "number_of_points": n,
        "vertex_cells": verts.GetNumberOfCells(),
        # one vertex cell per point, cell k = point k
        "vertex_k_is_point_k": bool(
            np.array_equal(conn, np.arange(n)) and np.array_equal(offsets, np.arange(n + 1))
        ),
        "other_cells": poly.GetNumberOfLines() + poly.GetNumberOfPolys() + poly.GetNumberOfStrips(),
        "arrays": {
            pd.GetArrayName(k): values(pd.GetArray(k)) for k in range(pd.GetNumberOfArrays())
        },
    }


def main():
    if len(sys.argv) != 2:
        fail("usage: check_vtk.py DIR")
    folder = sys.argv[1]
    out = {"vtk_version": vtk.vtkVersion.GetVTKVersion()}
    for pvd in sorted(f for f in os.listdir(folder) if f.endswith(".pvd")):
        root = ET.parse(os.path.join(folder, pvd)).getroot()
        if root.get("type") != "Collection":
            fail(f"{pvd}: not a Collection")
        sets = []
        for ds in root.iter("DataSet"):
            name = ds.get("file")
            path = os.path.join(folder, name)
            if not os.path.exists(path):
                fail(f"{pvd} names {name}, which is not there")
            try:
                data = image(path) if name.endswith(".vti") else polydata(path)
            except ReadError as e:
                fail(str(e))
            sets.append({"timestep": ds.get("timestep"), "part": ds.get("part"), "file": name, "data": data})
        out[pvd] = sets
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
