#!/usr/bin/env python3
"""Independent reader for crumple's VTK output (standard library only).

Usage: read_vtk.py RUN_DIR NODES [--any-nodes]   (NODES = 0: any count)

Parses RUN_DIR/sheet.pvd and every .vtu it lists with xml.etree, decodes
the inline base64 binary arrays (UInt64 header), and checks the node and
triangle counts, the fields and their sizes, finite values, valid
connectivity, and that the "displacement" field equals Points − reference.
If the meshio package is installed it reads the files with it as well.
Exits non-zero with a message on the first problem.
"""
import base64, math, struct, sys, os
import xml.etree.ElementTree as ET

TYPES = {"Float64": ("d", 8), "Int64": ("q", 8), "UInt8": ("B", 1)}

def decode(da):
    fmt, size = TYPES[da.get("type")]
    raw = base64.b64decode(da.text.strip())
    (nbytes,) = struct.unpack("<Q", raw[:8])
    body = raw[8:]
    if nbytes != len(body):
        raise SystemExit(f"{da.get('Name')}: header says {nbytes} bytes, found {len(body)}")
    return struct.unpack("<%d%s" % (nbytes // size, fmt), body)

def check_vtu(path, nodes):
    root = ET.parse(path).getroot()
    assert root.get("type") == "UnstructuredGrid", path
    piece = root.find("UnstructuredGrid/Piece")
    npts, ncells = int(piece.get("NumberOfPoints")), int(piece.get("NumberOfCells"))
    if nodes and npts != nodes:
        raise SystemExit(f"{path}: {npts} points, expected {nodes}")
    pts = decode(piece.find("Points/DataArray"))
    if len(pts) != 3 * npts or not all(math.isfinite(v) for v in pts):
        raise SystemExit(f"{path}: bad Points array")
    cells = {da.get("Name"): decode(da) for da in piece.find("Cells")}
    conn, offs, types = cells["connectivity"], cells["offsets"], cells["types"]
    if len(conn) != 3 * ncells or len(offs) != ncells or set(types) != {5}:
        raise SystemExit(f"{path}: bad cells")
    if min(conn) < 0 or max(conn) >= npts:
        raise SystemExit(f"{path}: connectivity out of range")
    fields = {}
    for da in piece.find("PointData"):
        v = decode(da)
        comps = int(da.get("NumberOfComponents"))
        if len(v) != comps * npts:
            raise SystemExit(f"{path}: field {da.get('Name')} has {len(v)} values")
        fields[da.get("Name")] = v
    need = ["displacement", "velocity", "reference", "energy_density",
            "stretching_energy_density", "bending_energy_density", "mean_curvature",
            "gaussian_curvature", "boundary", "strain_trace", "strain_det", "strain_equivalent"]
    for n in need:
        if n not in fields:
            raise SystemExit(f"{path}: missing field {n}")
    boundary = fields["boundary"]
    if set(boundary) - {0.0, 1.0} or not any(boundary):
        raise SystemExit(f"{path}: boundary flag is not 0/1 or flags no node")
    # Curvatures are NaN exactly on the boundary nodes; everything else is finite.
    for name, v in fields.items():
        if name in ("mean_curvature", "gaussian_curvature"):
            for x, b in zip(v, boundary):
                if math.isfinite(x) == (b == 1.0):
                    raise SystemExit(f"{path}: {name} must be NaN exactly on boundary nodes")
        elif not all(math.isfinite(x) for x in v):
            raise SystemExit(f"{path}: field {name} not finite")
    ref, disp = fields["reference"], fields["displacement"]
    err = max(abs(p - r - d) for p, r, d in zip(pts, ref, disp))
    scale = max(abs(p) for p in pts)
    if err > 1e-12 * scale:
        raise SystemExit(f"{path}: displacement != points - reference (error {err})")
    return npts, ncells

def main():
    run, nodes = sys.argv[1], int(sys.argv[2])
    pvd = ET.parse(os.path.join(run, "sheet.pvd")).getroot()
    sets = pvd.findall("Collection/DataSet")
    if not sets:
        raise SystemExit("sheet.pvd lists no snapshots")
    times = [float(d.get("timestep")) for d in sets]
    if times != sorted(times):
        raise SystemExit("snapshot times not increasing")
    for d in sets:
        check_vtu(os.path.join(run, d.get("file")), nodes)
    try:
        import meshio  # optional second reader
        m = meshio.read(os.path.join(run, sets[-1].get("file")))
        assert len(m.points) == nodes
        print("meshio: ok")
    except ImportError:
        pass
    print(f"{len(sets)} snapshots ok, {nodes} nodes")

main()
