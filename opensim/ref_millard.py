"""Millard2012EquilibriumMuscle's curves and rigid-tendon forces, by OpenSim itself.

Writes, under host/tests/opensim_ref/millard/:

  curves.csv  model, muscle, curve, x, value, d1: each of the four curves
              (getActiveForceLengthCurve, getForceVelocityCurve,
              getFiberForceLengthCurve, getTendonForceLengthCurve) of a few
              muscles, after initSystem (so with OpenSim's configuration
              adjustments of the curves), evaluated with calcValue and
              calcDerivative(x, 1) on a grid over and beyond its domain.
              Muscles: gait10dof18musc hamstrings_r, soleus_r; thoracoscapular
              TRIlong, DeltoideusScapula_M; Rajagopal2016 addbrev_r, soleus_r
              (its own active-curve properties); and two synthetic ones, each a
              default Millard2012EquilibriumMuscle with the properties of
              SYNTHETIC below set (model "synthetic"): "classic" (elastic
              tendon, fiber_damping 0: the active minimum raised to 0.1 and
              the end slopes of the force-velocity curve raised) and
              "custom" (every curve property set, the optional stiffness and
              curviness triples included).
  forces.csv  model, muscle, pose, l_mt, v_mt, so_active, rigid_active,
              rigid_passive: every muscle of gait10dof18musc and of the
              thoracoscapular model at POSES poses (every unlocked
              independent coordinate at a fraction of its range and a
              speed, alternating); l_mt = getLength, v_mt =
              getLengtheningSpeed; so_active =
              calcInextensibleTendonActiveFiberForce(s, 1) on the model as
              read (what StaticOptimization uses); rigid_active and
              rigid_passive = getActiveFiberForceAlongTendon and
              getPassiveFiberElasticForceAlongTendon at activation 1 on a
              copy with ignore_tendon_compliance set on every muscle (OpenSim
              computes the rigid-tendon fibre itself), realised to Dynamics.
  poses.csv   model, pose, coordinate, value, speed: every coordinate's
              value (rad or m) and speed at each pose of forces.csv (locked
              and constrained ones at their defaults).
"""

import os

import opensim as osim

import references as R

FOLDER = "millard"

MODELS = [
    ("gait10dof18musc", "gait10dof18musc/subject01.osim", ["hamstrings_r", "soleus_r"]),
    ("thoracoscapular", "thoracoscapular/ThoracoscapularShoulderModel.osim", ["TRIlong", "DeltoideusScapula_M"]),
    ("rajagopal", "rajagopal/Rajagopal2016.osim", ["addbrev_r", "soleus_r"]),
]
# the models whose every muscle goes into forces.csv
FORCES = ["gait10dof18musc", "thoracoscapular"]

# (case, muscle setters, {curve: [(setter, value)]}); shared with
# host/tests/millard.rs (synthetic_shapes)
SYNTHETIC = [
    ("classic", [("set_fiber_damping", 0.0), ("set_ignore_tendon_compliance", False)], {}),
    ("custom", [("set_fiber_damping", 0.05), ("set_ignore_tendon_compliance", False)], {
        "ActiveForceLengthCurve": [
            ("set_min_norm_active_fiber_length", 0.5), ("set_transition_norm_fiber_length", 0.8),
            ("set_max_norm_active_fiber_length", 1.7), ("set_shallow_ascending_slope", 0.6),
            ("set_minimum_value", 0.05)],
        "ForceVelocityCurve": [
            ("set_concentric_slope_at_vmax", 0.1), ("set_concentric_slope_near_vmax", 0.3),
            ("set_isometric_slope", 4.0), ("set_eccentric_slope_at_vmax", 0.05),
            ("set_eccentric_slope_near_vmax", 0.2), ("set_max_eccentric_velocity_force_multiplier", 1.6),
            ("set_concentric_curviness", 0.4), ("set_eccentric_curviness", 0.7)],
        "FiberForceLengthCurve": [
            ("set_strain_at_zero_force", 0.05), ("set_strain_at_one_norm_force", 0.6),
            ("set_stiffness_at_low_force", 0.3), ("set_stiffness_at_one_norm_force", 4.0),
            ("set_curviness", 0.6)],
        "TendonForceLengthCurve": [
            ("set_strain_at_one_norm_force", 0.04), ("set_stiffness_at_one_norm_force", 40.0),
            ("set_norm_force_at_toe_end", 0.6), ("set_curviness", 0.4)],
    }),
]

CURVES = [
    ("active", "getActiveForceLengthCurve", "ActiveForceLengthCurve", 0.3, 1.95, 34),
    ("velocity", "getForceVelocityCurve", "ForceVelocityCurve", -1.25, 1.25, 51),
    ("fiber", "getFiberForceLengthCurve", "FiberForceLengthCurve", 0.9, 1.9, 41),
    ("tendon", "getTendonForceLengthCurve", "TendonForceLengthCurve", 0.99, 1.08, 46),
]
# extra points: knots of the default curves and the domain ends
EXTRA_X = {
    "active": [0.4441, 0.73, 1.0, 1.8123, 0.5, 1.7],
    "velocity": [-1.0, -0.9, 0.0, 0.9, 1.0],
    "fiber": [1.0, 1.035, 1.7, 1.05, 1.6],
    "tendon": [1.0, 1.049, 1.04],
}
POSES = 6
FRACTIONS = [0.1, 0.3, 0.5, 0.7, 0.9, 0.02]
SPEEDS = [-6.0, 4.0, -1.5, 0.5, 8.0, -10.0]


def grid(lo, hi, n):
    return [lo + (hi - lo) * k / (n - 1) for k in range(n)]


def curve_rows(model_name, muscle_name, mus):
    rows = []
    for label, getter, _, lo, hi, n in CURVES:
        curve = getattr(mus, getter)()
        for x in sorted(set(grid(lo, hi, n) + EXTRA_X[label])):
            rows.append([model_name, muscle_name, label, R.fmt(x),
                         R.fmt(curve.calcValue(x)), R.fmt(curve.calcDerivative(x, 1))])
    return rows


def synthetic_muscle(setters, curve_setters):
    m = osim.Millard2012EquilibriumMuscle("m", 1000.0, 0.1, 0.2, 0.0)
    for name, value in setters:
        getattr(m, name)(value)
    for curve, sets in curve_setters.items():
        c = getattr(m, "upd_" + curve)()
        for name, value in sets:
            getattr(c, name)(value)
    m.finalizeFromProperties()
    return m


def free_coordinates(model, state):
    out = []
    cs = model.getCoordinateSet()
    for i in range(cs.getSize()):
        c = cs.get(i)
        if c.getLocked(state) or c.isConstrained(state):
            continue
        out.append(c)
    return out


def set_pose(model, state, k):
    coords = free_coordinates(model, state)
    for j, c in enumerate(coords):
        f = FRACTIONS[(k + j) % len(FRACTIONS)]
        c.setValue(state, c.getRangeMin() + f * (c.getRangeMax() - c.getRangeMin()), False)
        c.setSpeedValue(state, SPEEDS[(k + 2 * j) % len(SPEEDS)])
    model.realizeVelocity(state)


def pose_rows(model_name, model, state, k):
    rows = []
    cs = model.getCoordinateSet()
    for i in range(cs.getSize()):
        c = cs.get(i)
        rows.append([model_name, str(k), c.getName(), R.fmt(c.getValue(state)), R.fmt(c.getSpeedValue(state))])
    return rows


def force_rows(model_name, rel, poses):
    path = os.path.join(R.DATA, rel)
    model = osim.Model(path)
    state = model.initSystem()
    rigid = osim.Model(path)
    ms = rigid.getMuscles()
    for i in range(ms.getSize()):
        osim.Millard2012EquilibriumMuscle.safeDownCast(ms.get(i)).set_ignore_tendon_compliance(True)
    rstate = rigid.initSystem()
    rows = []
    for k in range(POSES):
        set_pose(model, state, k)
        set_pose(rigid, rstate, k)
        poses += pose_rows(model_name, model, state, k)
        rms = rigid.getMuscles()
        for i in range(rms.getSize()):
            osim.Millard2012EquilibriumMuscle.safeDownCast(rms.get(i)).setActivation(rstate, 1.0)
        rigid.realizeDynamics(rstate)
        mus = model.getMuscles()
        for i in range(mus.getSize()):
            m = osim.Millard2012EquilibriumMuscle.safeDownCast(mus.get(i))
            r = osim.Millard2012EquilibriumMuscle.safeDownCast(rms.get(i))
            l_mt, v_mt = m.getLength(state), m.getLengtheningSpeed(state)
            assert abs(r.getLength(rstate) - l_mt) <= 1e-15 * max(1.0, l_mt), m.getName()
            rows.append([model_name, m.getName(), str(k), R.fmt(l_mt), R.fmt(v_mt),
                         R.fmt(m.calcInextensibleTendonActiveFiberForce(state, 1.0)),
                         R.fmt(r.getActiveFiberForceAlongTendon(rstate)),
                         R.fmt(r.getPassiveFiberElasticForceAlongTendon(rstate))])
    return rows


def write(out_dir, fname, head, cols, rows):
    with open(os.path.join(out_dir, fname), "w") as fh:
        fh.write("\n".join(head + [",".join(cols)] + [",".join(r) for r in rows]) + "\n")


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    digests = []
    curves, forces, poses = [], [], []
    for name, rel, muscles in MODELS:
        path = os.path.join(R.DATA, rel)
        digests.append((rel, R.sha256(path)))
        model = osim.Model(path)
        model.initSystem()
        for mname in muscles:
            mus = osim.Millard2012EquilibriumMuscle.safeDownCast(model.getMuscles().get(mname))
            curves += curve_rows(name, mname, mus)
        if name in FORCES:
            forces += force_rows(name, rel, poses)
    for case, setters, curve_setters in SYNTHETIC:
        curves += curve_rows("synthetic", case, synthetic_muscle(setters, curve_setters))
    head = R.header(digests[0][0], digests[0][1]) + [
        "# model ../shared/opensim/%s sha256 %s" % d for d in digests[1:]]
    write(out_dir, "curves.csv", head, ["model", "muscle", "curve", "x", "value", "d1"], curves)
    write(out_dir, "forces.csv", head,
          ["model", "muscle", "pose", "l_mt", "v_mt", "so_active", "rigid_active", "rigid_passive"], forces)
    write(out_dir, "poses.csv", head, ["model", "pose", "coordinate", "value", "speed"], poses)
    return ["curves.csv", "forces.csv", "poses.csv"]
