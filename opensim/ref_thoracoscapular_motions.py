"""Generated shoulder motions of the thoracoscapular model, assembled by
OpenSim (issue #17): a straight-arm abduction in the thorax's frontal
plane and a flexion in its sagittal plane, each raising the arm from 20°
to 150° of thoracohumeral elevation in 2 s and lowering it in 2 s
(cosine profile: zero speed at the start, the top and the end), sampled
every 0.02 s (201 frames).

How a frame is made (the choices are ours; the rhythm is the classic
2:1 glenohumeral to scapulothoracic ratio of Inman et al. 1944, J Bone
Joint Surg 26:1–30):
- the thorax stays at its default pose, the elbow and forearm at their
  (locked) defaults, axial_rot at its default;
- the scapula's and clavicle's targets: scapula_upward_rot rises by a
  third of the elevation above 20° and clav_elev by a tenth, the other
  four at their defaults; OpenSim's assembler (Model::assemble, with the
  thorax and the glenohumeral coordinates held) then moves the clavicle
  and scapula as little as it can (its coordinate weights) to close the
  AC PointConstraint;
- plane_elv and shoulder_elv are then solved (Newton, finite-difference
  Jacobian) so that the humerus' long axis (its -y axis) points at the
  target elevation (angle from the thorax's -y axis) in the target plane
  (atan2(x, z) in the thorax frame: 0° frontal, 90° sagittal forward).

Writes host/tests/opensim_ref/thoracoscapular_motions/:
  abduction.csv, flexion.csv   time (s), then every coordinate (rad; the
                               thorax translations m): wmido's CSV motion
                               format, radians
  elevation.csv                motion, time, thoracohumeral elevation and
                               plane (deg) as OpenSim's poses give them,
                               the AC constraint's point gap (m)
Called by references.py (EXTRA).
"""

import math
import os

import numpy as np
import opensim as osim

import references as R

FOLDER = "thoracoscapular_motions"
REL_MODEL = "thoracoscapular/ThoracoscapularShoulderModel.osim"
DT = 0.02
HALF = 2.0  # s to raise, and again to lower
LOW, HIGH = 20.0, 150.0  # thoracohumeral elevation, deg
MOTIONS = [("abduction", 0.0), ("flexion", 90.0)]  # plane of elevation, deg
HELD = ["ground_thorax_rot_x", "ground_thorax_rot_y", "ground_thorax_rot_z",
        "plane_elv", "shoulder_elv", "axial_rot"]


def rotation(model, state, body):
    t = model.getBodySet().get(body).getTransformInGround(state)
    r = t.R()
    return np.array([[r.get(i, j) for j in range(3)] for i in range(3)])


def humerus_direction(model, state):
    """Elevation and plane (deg) of the humerus' long axis in the thorax."""
    model.realizePosition(state)
    d = rotation(model, state, "thorax").T @ (rotation(model, state, "humerus") @ np.array([0.0, -1.0, 0.0]))
    return np.array([math.degrees(math.acos(max(-1.0, min(1.0, -d[1])))), math.degrees(math.atan2(d[0], d[2]))])


def ac_gap(model, state):
    pc = osim.PointConstraint.safeDownCast(model.getConstraintSet().get("AC"))
    bodies = model.getBodySet()
    p1 = bodies.get("clavicle").findStationLocationInGround(state, pc.get_location_body_1())
    p2 = bodies.get("scapula").findStationLocationInGround(state, pc.get_location_body_2())
    return math.sqrt(sum((p1.get(i) - p2.get(i)) ** 2 for i in range(3)))


def elevation_at(t):
    s = t / HALF if t <= HALF else (2 * HALF - t) / HALF
    return LOW + (HIGH - LOW) * (1 - math.cos(math.pi * s)) / 2


def frame(model, state, default, elev, plane, guess):
    cs = model.getCoordinateSet()
    for name, v in default.items():
        if not cs.get(name).getLocked(state):
            cs.get(name).setValue(state, v, False)
    rise = math.radians(elev - LOW)
    cs.get("scapula_upward_rot").setValue(state, default["scapula_upward_rot"] + rise / 3, False)
    cs.get("clav_elev").setValue(state, default["clav_elev"] + rise / 10, False)
    for name in HELD:
        cs.get(name).setLocked(state, True)
    model.assemble(state)
    for name in HELD:
        cs.get(name).setLocked(state, False)
    target = np.array([elev, plane])
    x = np.array(guess, dtype=float)

    def at(x):
        cs.get("plane_elv").setValue(state, x[0], False)
        cs.get("shoulder_elv").setValue(state, x[1], False)
        return humerus_direction(model, state)

    for _ in range(30):
        r = at(x) - target
        if np.max(np.abs(r)) < 1e-10:
            break
        h = 1e-7
        J = np.column_stack([(at(x + h * e) - at(x)) / h for e in np.eye(2)])
        x = x - np.linalg.solve(J, r)
    else:
        raise RuntimeError("humerus direction not reached at elevation %g plane %g" % (elev, plane))
    at(x)
    return x


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(R.DATA, REL_MODEL)
    model = osim.Model(path)
    state = model.initSystem()
    cs = model.getCoordinateSet()
    names = [cs.get(i).getName() for i in range(cs.getSize())]
    default = {n: cs.get(n).getDefaultValue() for n in names}
    head = R.header(REL_MODEL, R.sha256(path))
    times = [round(k * DT, 10) for k in range(int(round(2 * HALF / DT)) + 1)]
    checks = []
    files = []
    for motion, plane in MOTIONS:
        rows = []
        guess = [default["plane_elv"], default["shoulder_elv"]]
        for t in times:
            elev = elevation_at(t)
            guess = frame(model, state, default, elev, plane, guess)
            got = humerus_direction(model, state)
            rows.append([R.fmt(t)] + [R.fmt(cs.get(n).getValue(state)) for n in names])
            checks.append([motion, R.fmt(t), R.fmt(got[0]), R.fmt(got[1]), R.fmt(ac_gap(model, state))])
        fname = motion + ".csv"
        with open(os.path.join(out_dir, fname), "w") as f:
            f.write("\n".join(head + ["# %s: see opensim/ref_thoracoscapular_motions.py; radians (thorax translations m)" % motion,
                                      ",".join(["time"] + names)] + [",".join(r) for r in rows]) + "\n")
        files.append(fname)
    with open(os.path.join(out_dir, "elevation.csv"), "w") as f:
        f.write("\n".join(head + ["motion,time,elevation_deg,plane_deg,ac_gap_m"] + [",".join(r) for r in checks]) + "\n")
    files.append("elevation.csv")
    return files


if __name__ == "__main__":
    osim.Logger.setLevelString("error")
    print(compute(os.path.join(R.OUT, FOLDER)))
