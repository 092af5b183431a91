"""OpenSim's StaticOptimization and JointReaction on the thoracoscapular
shoulder model along the generated abduction and flexion (issue #17).

The motions are host/tests/opensim_ref/thoracoscapular_motions/
{abduction,flexion}.csv (ref_thoracoscapular_motions.py: 20° -> 150° -> 20°
thoracohumeral elevation in 4 s, 201 frames, radians), written as a
temporary .mot (version 1, inDegrees=no). No filter
(lowpass_cutoff_frequency_for_coordinates -1: no padding, no resampling).

Two ways of giving OpenSim the motion:
- "states" (the reference): OpenSim's GCVSplineSet(5) of the coordinates,
  differentiated once, gives the coordinates' rates q̇ (wmido's
  Derivatives::QuinticSpline without a cut-off fits the same natural
  quintic interpolating spline); the speeds u = N(q)⁻¹ q̇ (Simbody's
  multiplyByNInv), which differ from q̇ for the ScapulothoracicJoint, whose
  speeds are angular velocities; a states file of q and u is the
  AnalyzeTool's states_file. SO's targets are then d/dt of its spline of
  these u, consistent with the AC constraint: OpenSim's SO meets its
  constraints (violation <= 3.2e-5 rad/s² at the first and last frames,
  ~1e-8 between).
- "coordinates" (what an OpenSim user gets from the coordinates file):
  AnalyzeTool puts the coordinates' spline rates q̇ into u as they are, so
  the scapula's speeds are Euler-angle rates taken for angular velocities;
  they violate the AC constraint's velocity equation (up to ~0.02 m/s) and
  SO's acceleration targets are inconsistent with it: IPOPT stops at its
  iteration limit at every frame with violations ~0.2-0.4 rad/s². Written
  as <motion>_coordinates_violation.csv and _activation.csv at every 20th
  frame, to show what differs.

StaticOptimization: use_muscle_physiology true (rigid tendon, active fibre
force only, as OpenSim's SO always does), activation exponent 2,
step_interval STEP below (2 for states: every 2nd frame keeps the files
near 400 KB), OpenSim's default IPOPT settings
(convergence criterion 1e-4, 100 iterations). The model's forces plus the
reserve actuator file below as force_set_files (appended, as OpenSim users
add reserves): a CoordinateActuator on every free coordinate (the three
thorax rotations too, which are unlocked in this model; its translations,
the elbow and pro_sup are locked), controls unbounded. The optimal forces
are ours: 100 N·m on the thorax rotations (they carry the arm's weight
about the ground), 10 N·m on the clavicle, scapula and glenohumeral
coordinates.

Then OpenSim's JointReaction analysis, same model, actuators and states,
fed OpenSim's own SO forces (forces_file = the SO force storage): the
GlenoHumeral joint's reaction on the child (humerus) at the child joint
frame's origin, expressed in ground.

Writes, under host/tests/opensim_ref/so_thoracoscapular/:

  thoracoscapular_reserves.xml
      the actuator file (reserves_xml below), the runs' force_set_files and the
      tests' --actuators.
  <motion>_activation.csv, <motion>_force.csv   (motion: abduction, flexion)
      "states": time (s), then every muscle's and reserve's control
      (dimensionless) or force (N, N·m), every 2nd frame (0, 0.04, … 4 s),
      as StaticOptimization stores them.
  <motion>_violation.csv
      time (s), OpenSim's SO performance (Σ a²) and its "Constraint
      violation" (the 2-norm of target minus achieved accelerations of the
      unconstrained coordinates, rad/s²) per frame, as its log prints them.
  <motion>_coordinates_violation.csv, <motion>_coordinates_activation.csv
      the same from the "coordinates" run, every 20th frame.
  <motion>_gh_reaction.csv
      "states": time (s), then GlenoHumeral_on_humerus_in_ground_fx, fy, fz (N),
      mx, my, mz (N·m, about the point), px, py, pz (m, the humerus joint
      frame's origin in ground) from JointReaction.
"""

import os
import re
import tempfile

import opensim as osim

import references as R

FOLDER = "so_thoracoscapular"
REL = "thoracoscapular/ThoracoscapularShoulderModel.osim"
MOTIONS = ["abduction", "flexion"]
MOTION_DIR = os.path.join(R.OUT, "thoracoscapular_motions")
THORAX = ["ground_thorax_rot_x", "ground_thorax_rot_y", "ground_thorax_rot_z"]
SHOULDER = ["clav_prot", "clav_elev", "scapula_abduction", "scapula_elevation",
            "scapula_upward_rot", "scapula_winging", "plane_elv", "shoulder_elv", "axial_rot"]
# (coordinate, optimal force N·m): ours, see the docstring
RESERVE_FORCES = [(c, 100.0) for c in THORAX] + [(c, 10.0) for c in SHOULDER]
END = 4.0
MAX_ITERATIONS = 100  # OpenSim's default
STEP = {"states": 2, "coordinates": 20}  # step_interval of each run
# the model's locked coordinates' generalized coordinates q (their Q slots;
# the unlocked ones are found by perturbation)


def reserves_xml():
    items = []
    for c, f in RESERVE_FORCES:
        items.append("""      <CoordinateActuator name="%s_reserve">
        <coordinate>%s</coordinate>
        <optimal_force>%g</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>""" % (c, c, f))
    return """<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
  <!-- reserve actuators of the thoracoscapular model (opensim/ref_so_thoracoscapular.py):
       one CoordinateActuator per free coordinate; optimal forces ours
       (100 N·m thorax rotations, 10 N·m the others), controls unbounded -->
  <ForceSet name="thoracoscapular_reserves">
    <objects>
%s
    </objects>
  </ForceSet>
</OpenSimDocument>
""" % "\n".join(items)


def write_mot(csv, mot, name):
    with open(csv) as f:
        lines = [l for l in f.read().splitlines() if l and not l.startswith("#")]
    labels = lines[0].split(",")
    with open(mot, "w") as f:
        f.write("%s\nversion=1\nnRows=%d\nnColumns=%d\ninDegrees=no\nendheader\n" % (name, len(lines) - 1, len(labels)))
        for l in lines:
            f.write("\t".join(l.split(",")) + "\n")


def q_slot(state, coordinate):
    """The index in the state's q of unlocked `coordinate`'s generalized
    coordinate (the one entry a change of its value moves)."""
    v = coordinate.getValue(state)
    q0 = [state.getQ().get(k) for k in range(state.getNQ())]
    coordinate.setValue(state, v + 1e-3, False)
    q1 = [state.getQ().get(k) for k in range(state.getNQ())]
    coordinate.setValue(state, v, False)
    moved = [k for k in range(len(q0)) if q0[k] != q1[k]]
    assert len(moved) == 1, (coordinate.getName(), moved)
    return moved[0]


def write_states(mot, states, name):
    """q as in `mot` and u = N(q)⁻¹ q̇ with q̇ from OpenSim's GCVSplineSet(5)
    of the coordinates, as an AnalyzeTool states file."""
    coords = osim.Storage(mot)
    rates = osim.GCVSplineSet(5, coords).constructStorage(1)
    model = osim.Model(os.path.join(R.DATA, REL))
    state = model.initSystem()
    cs = model.getCoordinateSet()
    labels = coords.getColumnLabels()
    names = [labels.get(i) for i in range(1, labels.getSize())]
    slots = [None if cs.get(n).getLocked(state) else q_slot(state, cs.get(n)) for n in names]
    matter = model.getMatterSubsystem()
    out = []
    for k in range(coords.getSize()):
        q, qdot_row = coords.getStateVector(k).getData(), rates.getStateVector(k).getData()
        qdot = osim.Vector(state.getNQ(), 0.0)
        for i, n in enumerate(names):
            c = cs.get(n)
            if not c.getLocked(state):  # locked: keeps its value, rate 0
                c.setValue(state, q.get(i), False)
                qdot.set(slots[i], qdot_row.get(i))
        model.realizePosition(state)
        u = osim.Vector(state.getNU(), 0.0)
        matter.multiplyByNInv(state, False, qdot, u)
        state.setU(u)
        out.append([coords.getStateVector(k).getTime()] + [cs.get(n).getValue(state) for n in names]
                   + [cs.get(n).getSpeedValue(state) for n in names])
    paths = [cs.get(n).getAbsolutePathString() for n in names]
    with open(states, "w") as f:
        f.write("%s\nversion=1\nnRows=%d\nnColumns=%d\ninDegrees=no\nendheader\n" % (name, len(out), 1 + 2 * len(names)))
        f.write("\t".join(["time"] + [p + "/value" for p in paths] + [p + "/speed" for p in paths]) + "\n")
        for r in out:
            f.write("\t".join(R.fmt(v) for v in r) + "\n")


def tool(work, name, source, kind, actuators):
    """An AnalyzeTool over `source`: a coordinates (.mot) or states file."""
    t = osim.AnalyzeTool()
    t.setName(name)
    t.setModelFilename(os.path.join(R.DATA, REL))
    if kind == "states":
        t.setStatesFileName(source)
    else:
        t.setCoordinatesFileName(source)
    t.setLowpassCutoffFrequency(-1)
    t.setInitialTime(0.0)
    t.setFinalTime(END)
    files = osim.ArrayStr()
    files.append(actuators)
    t.setForceSetFiles(files)
    t.setReplaceForceSet(False)
    t.setResultsDir(work)
    t.setOutputPrecision(17)
    return t


def run_so(work, name, source, kind, actuators):
    """OpenSim's SO; returns the activation and force storages' paths and
    the per-frame (time, performance, violation) from its log."""
    t = tool(work, name, source, kind, actuators)
    so = osim.StaticOptimization()
    so.setName("StaticOptimization")
    so.setUseMusclePhysiology(True)
    so.setActivationExponent(2)
    so.setStepInterval(STEP[kind])
    so.setMaxIterations(MAX_ITERATIONS)
    t.getAnalysisSet().cloneAndAppend(so)
    setup = os.path.join(work, name + "_so_setup.xml")
    t.printToXML(setup)
    log = os.path.join(work, name + "_so.log")
    osim.Logger.removeFileSink()  # OpenSim's default opensim.log
    osim.Logger.setLevelString("info")
    osim.Logger.addFileSink(log)
    try:
        osim.AnalyzeTool(setup).run()
    finally:
        osim.Logger.removeFileSink()
        osim.Logger.setLevelString("error")
    pattern = re.compile(r"time = (\S+) Performance = (\S+) Constraint violation = (\S+)")
    perf = []
    with open(log) as f:
        for line in f:
            m = pattern.search(line)
            if m:
                perf.append(tuple(float(v) for v in m.groups()))
    return [os.path.join(work, "%s_StaticOptimization_%s.sto" % (name, k)) for k in ["activation", "force"]], perf


def run_reaction(work, name, source, actuators, forces):
    t = tool(work, name, source, "states", actuators)
    jr = osim.JointReaction()
    jr.setName("JointReaction")
    jr.setForcesFileName(forces)
    for setter, value in [(jr.setJointNames, "GlenoHumeral"), (jr.setOnBody, "child"), (jr.setInFrame, "ground")]:
        a = osim.ArrayStr()
        a.append(value)
        setter(a)
    jr.setStepInterval(STEP["states"])
    t.getAnalysisSet().cloneAndAppend(jr)
    setup = os.path.join(work, name + "_jr_setup.xml")
    t.printToXML(setup)
    osim.AnalyzeTool(setup).run()
    return os.path.join(work, "%s_JointReaction_ReactionLoads.sto" % name)


def violation_rows(perf):
    return (["# from OpenSim's SO log (printPerformance): Σ a² and the 2-norm of target minus achieved "
             "accelerations of the unconstrained coordinates (rad/s²)", "time,performance,constraint_violation"]
            + [",".join(R.fmt(v) for v in p) for p in perf])


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    head = R.header(REL, R.sha256(os.path.join(R.DATA, REL)))
    files = []
    work = tempfile.mkdtemp(prefix="wmido-so-thoracoscapular-")
    cwd = os.getcwd()
    os.chdir(work)  # OpenSim writes its log into the working folder

    def write(name, lines):
        with open(os.path.join(out_dir, name), "w") as f:
            f.write("\n".join(head + lines) + "\n")
        files.append(name)

    try:
        actuators = os.path.join(out_dir, "thoracoscapular_reserves.xml")
        with open(actuators, "w") as f:
            f.write(reserves_xml())
        files.append("thoracoscapular_reserves.xml")
        for motion in MOTIONS:
            mot = os.path.join(work, motion + ".mot")
            write_mot(os.path.join(MOTION_DIR, motion + ".csv"), mot, motion)
            states = os.path.join(work, motion + "_states.sto")
            write_states(mot, states, motion)
            common = ("no filter, GCV quintic splines; force_set_files thoracoscapular_reserves.xml; "
                      "StaticOptimization use_muscle_physiology true, activation_exponent 2")
            what = "# %s (thoracoscapular_motions/%s.csv) as states q, u = N⁻¹ q̇; %s, step_interval %d" % (
                motion, motion, common, STEP["states"])
            (act, force), perf = run_so(work, motion, states, "states", actuators)
            write("%s_activation.csv" % motion, [what] + R.sto_rows(act))
            write("%s_force.csv" % motion, [what] + R.sto_rows(force))
            write("%s_violation.csv" % motion, [what] + violation_rows(perf))
            reaction = run_reaction(work, motion, states, actuators, force)
            write("%s_gh_reaction.csv" % motion, [what, "# JointReaction GlenoHumeral, on child, in ground, "
                                                  "forces_file = OpenSim's SO forces above"] + R.sto_rows(reaction))
            what = "# %s (thoracoscapular_motions/%s.csv) as coordinates (u = q̇); %s, step_interval %d" % (
                motion, motion, common, STEP["coordinates"])
            (act, _), perf = run_so(work, motion + "_coordinates", mot, "coordinates", actuators)
            write("%s_coordinates_activation.csv" % motion, [what] + R.sto_rows(act))
            write("%s_coordinates_violation.csv" % motion, [what] + violation_rows(perf))
    finally:
        os.chdir(cwd)
    return files
