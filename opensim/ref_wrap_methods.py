"""WrapEllipsoid's other methods and WrapSphere (issue #16 item 4): arm26
asks for the default `hybrid` in every PathWrap; here every PathWrap's
method is set to `midpoint`, then to `axial`, and then (method hybrid) both
of arm26's WrapEllipsoids are made WrapSpheres of radius 0.02 m in their
frames (`spheres`); OpenSim computes, on a grid of poses, the length and
the moment arm about every coordinate of the muscles that wrap them
(TRIlong, BIClong).

Writes host/tests/opensim_ref/wrap_methods/arm26_<variant>.csv: columns
frame, the coordinates, muscle, length, ma_<coordinate>; 17 significant
digits, the header of references.py. Called by references.py (EXTRA)."""

import os
import re
import tempfile

import opensim as osim

import references as R

FOLDER = "wrap_methods"

REL_MODEL = "arm26/arm26.osim"
MUSCLES = ["TRIlong", "BIClong"]
# (variant, PathWrap method, ellipsoids made spheres)
METHODS = [
    ("midpoint", osim.PathWrap.midpoint, False),
    ("axial", osim.PathWrap.axial, False),
    ("spheres", osim.PathWrap.hybrid, True),
]
SPHERE_RADIUS = "0.02"


def as_spheres(text):
    """arm26's text with every WrapEllipsoid a WrapSphere of SPHERE_RADIUS
    (also what host/tests/opensim_kinematics.rs does to it)."""
    text = text.replace("<WrapEllipsoid ", "<WrapSphere ").replace("</WrapEllipsoid>", "</WrapSphere>")
    return re.sub(r"<dimensions>[^<]*</dimensions>", "<radius>%s</radius>" % SPHERE_RADIUS, text)
# samples over each free coordinate's range (a grid)
SAMPLES = {"r_shoulder_elev": 13, "r_elbow_flex": 4}


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(R.DATA, REL_MODEL)
    written = []
    for name, method, spheres in METHODS:
        if spheres:
            with open(path) as f:
                text = as_spheres(f.read())
            tmp = os.path.join(tempfile.mkdtemp(prefix="wmido-wrap-"), "arm26_spheres.osim")
            with open(tmp, "w") as f:
                f.write(text)
            model = osim.Model(tmp)
        else:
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
        if spheres:
            head.append("# every WrapEllipsoid made a WrapSphere of radius %s (method hybrid)" % SPHERE_RADIUS)
        else:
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
