"""Inverse-dynamics references computed by OpenSim itself (issue #16 items 5, 7a).

Called from references.py (EXTRA, folder host/tests/opensim_ref/inverse_dynamics/).
Writes:

  <model>_states.csv   for arm26, thoracoscapular, gait10dof18musc and rajagopal:
                       STATES random states (seeded, deterministic), each a
                       row per coordinate in multibody-tree order: state,
                       time (s), coordinate, motion type (rotational, translational,
                       coupled), q (rad or m; uniform in the coordinate's
                       range, a locked one's value as the state keeps it), u (uniform in [-1, 1]), u-dot (uniform in
                       [-5, 5]) and OpenSim's generalized force
                       InverseDynamicsSolver(model).solve(state, u-dot)
                       (N m or N). Every force of the ForceSet is disabled
                       (muscles and the rest), gravity on; constraints are
                       ignored, as the solver does (couplers and locks are
                       not made consistent: q is what is written).
  arm26_loads.xml,     an ExternalLoads file of our own on arm26 (two
  arm26_loads.mot      ExternalForces: force, point and torque with the
                       point in ground and the force in another body; a
                       point in the body itself; a force at the origin in
                       another body's frame; a pure torque) and
                       its data, 7 samples, so that the loads are natural
                       cubic GCV splines in time
  arm26_loads_states.csv  as <model>_states.csv, with those loads, each state
                       at its own time (between and beyond the samples)
  functions.csv        OpenSim's interpolants of one column of data:
                       GCVSpline(3, x, y) (error variance 0) and
                       PiecewiseLinearFunction, with their first
                       derivatives, at points inside and beyond the data
  gait_walk_check.csv  InverseDynamicsTool on gait10dof18musc with
                       subject01_walk_grf.xml and walk_Setup_ID.xml's
                       settings (6 Hz, Muscles excluded, 0-2.5 s), compared
                       with the committed subject01_walk_ID.sto: per column
                       the largest absolute difference (the file prints 8
                       decimals); the script fails if one exceeds 1e-3
"""

import math
import os
import random
import shutil
import tempfile

import opensim as osim

import references as R

FOLDER = "inverse_dynamics"

STATES = 5
SEED = 16
MODELS = [
    ("arm26", "arm26/arm26.osim"),
    ("thoracoscapular", "thoracoscapular/ThoracoscapularShoulderModel.osim"),
    ("gait10dof18musc", "gait10dof18musc/subject01.osim"),
    ("rajagopal", "rajagopal/Rajagopal2016.osim"),
]
MOTION = {0: "undefined", 1: "rotational", 2: "translational", 3: "coupled"}


def tree_coordinates(model, state):
    """The coordinates in multibody-tree order (the order of their u in the
    state; getCoordinatesInMultibodyTreeOrder is not wrapped in Python)."""
    cs = model.getCoordinateSet()
    coords = [cs.get(i) for i in range(cs.getSize())]
    index = u_index(model, state, coords)
    return [c for _, c in sorted(zip(index, coords), key=lambda p: p[0])]


def u_index(model, state, coords):
    """Each coordinate's index in the state's u (mobility order)."""
    out = []
    for c in coords:
        for d in coords:
            d.setSpeedValue(state, 0.0)
        c.setSpeedValue(state, 1.0)
        u = state.getU()
        hits = [i for i in range(u.size()) if u.get(i) == 1.0]
        assert len(hits) == 1, c.getName()
        out.append(hits[0])
    return out


def muscle_free(path, loads_xml=None):
    model = osim.Model(path)
    fs = model.getForceSet()
    for i in range(fs.getSize()):
        fs.get(i).set_appliesForce(False)
    if loads_xml is not None:
        model.addModelComponent(osim.ExternalLoads(loads_xml, True))
    state = model.initSystem()
    return model, state


def random_states(model, state, rng, times):
    coords = tree_coordinates(model, state)
    index = u_index(model, state, coords)
    assert index == sorted(index)
    solver = osim.InverseDynamicsSolver(model)
    rows = []
    for s, t in enumerate(times):
        state.setTime(t)
        q = [rng.uniform(c.getRangeMin(), c.getRangeMax()) for c in coords]
        u = [rng.uniform(-1.0, 1.0) for _ in coords]
        ud = [rng.uniform(-5.0, 5.0) for _ in coords]
        for c, x, v in zip(coords, q, u):
            c.setValue(state, x, False)
            c.setSpeedValue(state, v)
        # a locked coordinate keeps its value: write what the state holds
        q = [c.getValue(state) for c in coords]
        u = [c.getSpeedValue(state) for c in coords]
        model.realizeVelocity(state)
        udot = osim.Vector(state.getNU(), 0.0)
        for k, a in zip(index, ud):
            udot.set(k, a)
        tau = solver.solve(state, udot)
        for c, k, x, v, a in zip(coords, index, q, u, ud):
            rows.append([str(s), R.fmt(t), c.getName(), MOTION[c.getMotionType()], R.fmt(x), R.fmt(v), R.fmt(a),
                         R.fmt(tau.get(k))])
    return rows


STATE_COLUMNS = "state,time,coordinate,motion,q,u,udot,generalized_force"


def write(out_dir, fname, head, lines):
    with open(os.path.join(out_dir, fname), "w") as fh:
        fh.write("\n".join(head + lines) + "\n")


# Our own ExternalLoads on arm26: (name, body, force frame, point frame,
# force id, point id, torque id); the data columns below.
LOADS = [
    ("hand", "r_ulna_radius_hand", "r_humerus", "ground", "hand_force_v", "hand_force_p", "hand_torque_"),
    ("grip", "r_ulna_radius_hand", "ground", "r_ulna_radius_hand", "grip_v", "grip_p", None),
    ("push", "r_humerus", "r_ulna_radius_hand", None, "push_v", None, None),
    ("twist", "r_humerus", "ground", None, None, None, "twist_"),
]
LOAD_TIMES = [0.0, 0.1, 0.25, 0.3, 0.45, 0.6, 0.7]


def load_data():
    cols = ["hand_force_vx", "hand_force_vy", "hand_force_vz", "hand_force_px", "hand_force_py", "hand_force_pz",
            "hand_torque_x", "hand_torque_y", "hand_torque_z", "push_vx", "push_vy", "push_vz",
            "grip_vx", "grip_vy", "grip_vz", "grip_px", "grip_py", "grip_pz", "twist_x", "twist_y", "twist_z"]
    rows = []
    for t in LOAD_TIMES:
        w = 2.0 * math.pi * t
        rows.append([t, 20.0 * math.sin(w), -15.0 + 5.0 * t, 8.0 * math.cos(w),
                     0.05 + 0.1 * t, 0.45 - 0.2 * t * t, 0.2 + 0.03 * math.sin(3.0 * w),
                     1.5 * math.cos(w), -0.5 + t, 0.8 * math.sin(w),
                     3.0 - 4.0 * t, 6.0 * t * t, -2.0 + math.sin(w),
                     -4.0 + 3.0 * math.cos(w), 7.0 * t, 2.0, 0.01, -0.25 + 0.05 * t, 0.02 * math.sin(w),
                     0.3 * t, -0.2, 0.6 * math.cos(w)])
    return cols, rows


def loads_files(out_dir):
    cols, rows = load_data()
    mot = ["arm26 external loads (wmido test data)", "version=1", "nRows=%d" % len(rows),
           "nColumns=%d" % (len(cols) + 1), "inDegrees=no", "endheader", "\t".join(["time"] + cols)]
    mot += ["\t".join(R.fmt(x) for x in r) for r in rows]
    with open(os.path.join(out_dir, "arm26_loads.mot"), "w") as fh:
        fh.write("\n".join(mot) + "\n")
    el = osim.ExternalLoads()
    el.setName("arm26_loads")
    el.setDataFileName("arm26_loads.mot")
    for name, body, fframe, pframe, fid, pid, tid in LOADS:
        f = osim.ExternalForce()
        f.setName(name)
        f.set_applied_to_body(body)
        f.set_force_expressed_in_body(fframe)
        if pframe is not None:
            f.set_point_expressed_in_body(pframe)
        if fid is not None:
            f.set_force_identifier(fid)
        if pid is not None:
            f.set_point_identifier(pid)
        if tid is not None:
            f.set_torque_identifier(tid)
        f.set_data_source_name("arm26_loads.mot")
        el.cloneAndAppend(f)
    el.printToXML(os.path.join(out_dir, "arm26_loads.xml"))
    return os.path.join(out_dir, "arm26_loads.xml")


def functions_rows(tmp):
    """GCVSpline(3) as ExternalForce makes it (through GCVSplineSet on a
    Storage, error variance 0: the Python wrapper takes no arrays) and
    PiecewiseLinearFunction through the first 7, 3 and 2 points."""
    x = [0.0, 0.1, 0.25, 0.3, 0.45, 0.6, 0.7]
    y = [1.0, 2.5, -0.5, 0.3, 4.0, 3.5, -1.0]
    path = os.path.join(tmp, "function.mot")
    with open(path, "w") as fh:
        fh.write("f\nversion=1\nnRows=%d\nnColumns=2\ninDegrees=no\nendheader\ntime\ty\n" % len(x))
        fh.write("".join("%s\t%s\n" % (R.fmt(a), R.fmt(b)) for a, b in zip(x, y)))
    storage = osim.Storage(path)
    splines = osim.GCVSplineSet(3, storage, 0.0)
    gcv = splines.get(0)
    d1 = osim.StdVectorInt()
    d1.append(0)
    at = [-0.1 + 0.05 * k for k in range(19)] + x
    rows = []
    for n in (7, 3, 2):
        pl = osim.PiecewiseLinearFunction()
        for a, b in zip(x[:n], y[:n]):
            pl.addPoint(a, b)
        for t in at:
            rows.append(["piecewise_linear_%d" % n, R.fmt(t), R.fmt(pl.calcValue(osim.Vector(1, t))),
                         R.fmt(pl.calcDerivative(d1, osim.Vector(1, t)))])
    for t in at:
        rows.append(["gcv3", R.fmt(t), R.fmt(gcv.calcValue(osim.Vector(1, t))),
                     R.fmt(gcv.calcDerivative(d1, osim.Vector(1, t)))])
    return rows


def gait_check(tmp):
    d = os.path.join(R.DATA, "gait10dof18musc")
    tool = osim.InverseDynamicsTool()
    model = osim.Model(os.path.join(d, "subject01.osim"))  # kept alive while the tool runs
    tool.setModel(model)
    tool.setCoordinatesFileName(os.path.join(d, "subject01_walk_IK.mot"))
    tool.setExternalLoadsFileName(os.path.join(d, "subject01_walk_grf.xml"))
    tool.setLowpassCutoffFrequency(6.0)
    tool.setStartTime(0.0)
    tool.setEndTime(2.5)
    exclude = osim.ArrayStr()
    exclude.append("Muscles")
    tool.setExcludedForces(exclude)
    tool.setResultsDir(tmp)
    tool.setOutputGenForceFileName("walk_ID.sto")
    assert tool.run()
    ours = osim.Storage(os.path.join(tmp, "walk_ID.sto"))
    ref = osim.Storage(os.path.join(d, "subject01_walk_ID.sto"))
    assert ours.getSize() == ref.getSize(), (ours.getSize(), ref.getSize())
    labels = ref.getColumnLabels()
    rows = []
    for j in range(1, labels.getSize()):
        name = labels.get(j)
        a, b = osim.ArrayDouble(), osim.ArrayDouble()
        ours.getDataColumn(name, a)
        ref.getDataColumn(name, b)
        worst = max(abs(a.get(i) - b.get(i)) for i in range(ref.getSize()))
        assert worst <= 1e-3, (name, worst)
        rows.append([name, "%.1e" % worst])
    return rows


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    files = []
    for name, rel in MODELS:
        path = os.path.join(R.DATA, rel)
        model, state = muscle_free(path)
        rng = random.Random("%s-%d" % (name, SEED))
        rows = random_states(model, state, rng, [0.0] * STATES)
        head = R.header(rel, R.sha256(path)) + [
            "# every ForceSet force disabled, gravity on; InverseDynamicsSolver.solve(state, udot);"
            " rows per state in multibody-tree order"]
        write(out_dir, "%s_states.csv" % name, head[:3] + [STATE_COLUMNS] + head[3:],
              [",".join(r) for r in rows])
        files.append("%s_states.csv" % name)
    rel = "arm26/arm26.osim"
    path = os.path.join(R.DATA, rel)
    xml = loads_files(out_dir)
    model, state = muscle_free(path, xml)
    rng = random.Random("arm26-loads-%d" % SEED)
    rows = random_states(model, state, rng, [0.0, 0.05, 0.27, 0.52, 0.7, 0.85, -0.1])
    write(out_dir, "arm26_loads_states.csv", R.header(rel, R.sha256(path)) + [STATE_COLUMNS],
          [",".join(r) for r in rows])
    files += ["arm26_loads.xml", "arm26_loads.mot", "arm26_loads_states.csv"]
    head = ["# OpenSim %s (pip opensim), computed by OpenSim itself" % osim.GetVersion(),
            "# x 0 0.1 0.25 0.3 0.45 0.6 0.7; y 1 2.5 -0.5 0.3 4 3.5 -1 (piecewise_linear_n: the first n)",
            "# generated by: %s" % R.COMMAND]
    tmp = tempfile.mkdtemp(prefix="wmido-gait-id-")
    try:
        write(out_dir, "functions.csv", head + ["function,x,value,derivative"],
              [",".join(r) for r in functions_rows(tmp)])
        rows = gait_check(tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    files.append("functions.csv")
    rel = "gait10dof18musc/subject01.osim"
    head = R.header(rel, R.sha256(os.path.join(R.DATA, rel))) + [
        "# InverseDynamicsTool, subject01_walk_grf.xml, 6 Hz, Muscles excluded, 0-2.5 s vs subject01_walk_ID.sto"]
    write(out_dir, "gait_walk_check.csv", head[:3] + ["column,max_abs_difference"] + head[3:],
          [",".join(r) for r in rows])
    files.append("gait_walk_check.csv")
    return files
