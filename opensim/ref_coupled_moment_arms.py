"""Moment arms about coupled coordinates (issue #16 item 3): OpenSim's
MomentArmSolver projects the unit speed of a coordinate onto the model's
constraints (computeCouplingVector, Simbody's projectU) and takes the
moment arm along that coupled motion. Rajagopal2016's knees are
CoordinateCouplerConstraints (knee_angle_r_beta = f(knee_angle_r)): here
the right knee is swept over its range (the other coordinates at their
defaults, the couplers applied as references.py's set_pose does), and
OpenSim computes the length and the moment arm about the right leg's
coordinates of the muscles that cross the right knee.

Writes host/tests/opensim_ref/coupled_moment_arms/rajagopal_coordinates.csv
(frame, every coordinate) and rajagopal_moment_arms.csv (frame, muscle,
length, ma_<coordinate>); 17 significant digits, the header of
references.py. Called by references.py (EXTRA)."""

import os

import opensim as osim

import references as R

FOLDER = "coupled_moment_arms"

REL_MODEL = "rajagopal/Rajagopal2016.osim"
SWEPT = "knee_angle_r"
SAMPLES = 7
MUSCLES = ["recfem_r", "vasint_r", "vaslat_r", "vasmed_r", "bflh_r", "bfsh_r", "semimem_r",
           "semiten_r", "gaslat_r", "gasmed_r", "sart_r", "grac_r", "tfl_r"]
ARMS = ["hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "knee_angle_r_beta",
        "ankle_angle_r"]


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(R.DATA, REL_MODEL)
    model = osim.Model(path)
    state = model.initSystem()
    couple = R.couplers(model)
    cs = model.getCoordinateSet()
    cnames = [cs.get(i).getName() for i in range(cs.getSize())]
    default = {n: cs.get(n).getValue(state) for n in cnames}
    lo, hi = cs.get(SWEPT).getRangeMin(), cs.get(SWEPT).getRangeMax()
    frames = [dict(default, **{SWEPT: lo + (hi - lo) * k / (SAMPLES - 1)}) for k in range(SAMPLES)]
    head = R.header(REL_MODEL, R.sha256(path))
    coord_rows, rows = [], []
    for i, frame in enumerate(frames):
        R.set_pose(model, state, frame, couple)
        coord_rows.append([str(i)] + [R.fmt(cs.get(n).getValue(state)) for n in cnames])
        for m in MUSCLES:
            mus = model.getMuscles().get(m)
            rows.append([str(i), m, R.fmt(mus.getLength(state))]
                        + [R.fmt(mus.computeMomentArm(state, cs.get(c))) for c in ARMS])
    files = {
        "rajagopal_coordinates.csv": (["frame"] + cnames, coord_rows),
        "rajagopal_moment_arms.csv": (["frame", "muscle", "length"] + ["ma_" + c for c in ARMS], rows),
    }
    for fname, (cols, body) in files.items():
        with open(os.path.join(out_dir, fname), "w") as fh:
            fh.write("\n".join(head + [",".join(cols)] + [",".join(r) for r in body]) + "\n")
    return list(files)
