"""WrapEllipsoid's other methods (issue #16 item 4): arm26 asks for the
default `hybrid` in every PathWrap; here every PathWrap's method is set to
`midpoint`, then to `axial`, and OpenSim computes, on a grid of poses, the
length and the moment arm about every coordinate of the muscles that wrap
an ellipsoid (TRIlong, BIClong).

Writes host/tests/opensim_ref/wrap_methods/arm26_<method>.csv: columns
frame, the coordinates, muscle, length, ma_<coordinate>; 17 significant
digits, the header of references.py. Called by references.py (EXTRA)."""

import os

import opensim as osim

import references as R

FOLDER = "wrap_methods"

REL_MODEL = "arm26/arm26.osim"
MUSCLES = ["TRIlong", "BIClong"]
METHODS = [("midpoint", osim.PathWrap.midpoint), ("axial", osim.PathWrap.axial)]
# samples over each free coordinate's range (a grid)
SAMPLES = {"r_shoulder_elev": 13, "r_elbow_flex": 4}


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(R.DATA, REL_MODEL)
    written = []
    for name, method in METHODS:
        model = osim.Model(path)
        for m in MUSCLES:
            ws = model.getMuscles().get(m).getGeometryPath().updWrapSet()
            for i in range(ws.getSize()):
                ws.get(i).setMethod(method)
        state = model.initSystem()
        cs = model.getCoordinateSet()
        cnames = [cs.get(i).getName() for i in range(cs.getSize())]
        grid = [{}]
        for c in cnames:
            lo, hi, n = cs.get(c).getRangeMin(), cs.get(c).getRangeMax(), SAMPLES[c]
            grid = [dict(g, **{c: lo + (hi - lo) * k / (n - 1)}) for g in grid for k in range(n)]
        head = R.header(REL_MODEL, R.sha256(path))
        head.append("# every PathWrap of %s with method %s" % (", ".join(MUSCLES), name))
        rows = []
        for i, frame in enumerate(grid):
            R.set_pose(model, state, frame, [])
            for m in MUSCLES:
                mus = model.getMuscles().get(m)
                rows.append([str(i)] + [R.fmt(frame[c]) for c in cnames] + [m, R.fmt(mus.getLength(state))]
                            + [R.fmt(mus.computeMomentArm(state, cs.get(c))) for c in cnames])
        fname = "arm26_%s.csv" % name
        cols = ["frame"] + cnames + ["muscle", "length"] + ["ma_" + c for c in cnames]
        with open(os.path.join(out_dir, fname), "w") as fh:
            fh.write("\n".join(head + [",".join(cols)] + [",".join(r) for r in rows]) + "\n")
        written.append(fname)
    return written
