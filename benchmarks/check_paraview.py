"""Read an exported T1 path with ParaView itself (pvpython) and print what it sees.

Run with ParaView's Python, not the project's::

    intercalate export out/pv/t1.pvd --cells 64 --seed 1 --edge 0 -K 6
    xvfb-run pvpython benchmarks/check_paraview.py out/pv/t1.pvd

For each time of the collection it prints the number of cells, the bounds, the centroid of the
four T1 cells (by ``role_name``) against the box centre, and the ``time_meaning`` and
``role_legend`` strings; it exits 1 if a snapshot cannot be read or lacks those arrays.
"""

import sys

from paraview import servermanager
from paraview.simple import PVDReader


def main(path):
    reader = PVDReader(FileName=path)
    times = list(reader.TimestepValues)
    print(f"{path}: {len(times)} times, from {times[0]:+.4f} to {times[-1]:+.4f}")
    ok = True
    for t in times:
        reader.UpdatePipeline(t)
        data = servermanager.Fetch(reader)
        if data.IsA("vtkMultiBlockDataSet"):
            data = data.GetBlock(0)
        cd, fd = data.GetCellData(), data.GetFieldData()
        names = cd.GetAbstractArray("role_name")
        image = cd.GetArray("image")
        meaning = fd.GetAbstractArray("time_meaning")
        box = fd.GetArray("box")
        if names is None or meaning is None or box is None:
            print(f"  t = {t:+.4f}: missing role_name, time_meaning or box")
            ok = False
            continue
        lx, ly = box.GetTuple(0)
        cents = []
        for c in range(data.GetNumberOfCells()):
            if image is not None and image.GetValue(c) != 0:
                continue
            if names.GetValue(c) in ("E1", "E2", "S1", "S2"):
                pts = data.GetCell(c).GetPoints()
                xs = [pts.GetPoint(k) for k in range(pts.GetNumberOfPoints())]
                cents.append((sum(p[0] for p in xs) / len(xs), sum(p[1] for p in xs) / len(xs)))
        far = max(((x - lx / 2) ** 2 + (y - ly / 2) ** 2) ** 0.5 for x, y in cents)
        print(
            f"  t = {t:+.4f}: {data.GetNumberOfCells()} cells, bounds "
            f"{tuple(round(b, 3) for b in data.GetBounds()[:4])}, T1 cells "
            f"{len(cents)}, farthest {far:.3f} from the box centre"
        )
    print(f"  time_meaning: {meaning.GetValue(0)}")
    print(f"  role_legend: {fd.GetAbstractArray('role_legend').GetValue(0)}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
