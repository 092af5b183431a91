"""OpenSim's StaticOptimization on gait10dof18musc along its walking trial.

subject01.osim along subject01_walk_IK.mot with the ground reaction forces
of subject01_walk_grf.xml (its data file's path made absolute in a
temporary copy), run by OpenSim's AnalyzeTool over walk_Setup_ID.xml's
time range (0-2.5 s) and 6 Hz low-pass of the coordinates, with the
StaticOptimization analysis (use_muscle_physiology true, activation
exponent 2, convergence criterion 1e-4, 100 iterations: OpenSim's
defaults) and the actuator file below as force_set_files (appended to the
model's forces). Writes, under host/tests/opensim_ref/so_gait/:

  gait10dof_actuators.xml
      the actuator file: OpenSim's own gait tutorial reserve file,
      opensim-org/opensim-models @ 20a888b9655e73fb84963d6e03eee3752cf6074b,
      Pipelines/Gait10dof18musc/OutputReference/gait10dof_Reserve_Actuators.xml,
      with its values unchanged: residual forces FX (optimal force 1 N) and
      FY (2 N) as PointActuators on the pelvis at (-0.034, 0, 0), force in
      ground, the residual moment MZ (1 N·m) as a TorqueActuator on the
      pelvis about ground z, and a CoordinateActuator reserve (1 N·m) on
      each joint coordinate. The model is planar (pelvis tilt, tx, ty), so
      the tutorial has no FZ, MX, MY and neither does this file.
  walk_activation.csv, walk_force.csv
      time (s), then every muscle's and actuator's activation or control
      (dimensionless) or force (N, N·m) at each of the analysis' frames, as
      StaticOptimization stores them.
  passive_activation.csv, passive_force.csv
      the same with PASSIVE added to the model's ForceSet (every fifth
      frame, to keep the files small): OpenSim's gait tutorial's ankle
      spring (Tutorials/Working_with_Static_Optimization/addAnkleSpring.py
      of the same commit: a CoordinateLimitForce on ankle_angle_r, upper
      stiffness 30 N·m/deg above 5 deg, lower stiffness 1 N·m/deg below
      -90 deg, damping 0.01 N·m/(deg/s), transition 2 deg) and a
      SpringGeneralizedForce on knee_angle_l (ours: stiffness 20 N·m/rad,
      rest length -0.5 rad, viscosity 0.5 N·m·s/rad), which OpenSim's SO
      puts on the right-hand side.
  passive_id.csv
      time (s), then every coordinate's generalized force (N·m, N) from
      OpenSim's InverseDynamicsTool on the model with PASSIVE (muscles
      excluded, the ground reactions, 6 Hz, 0-2.5 s), every fifth frame.
  passive_samples.csv
      force, q (rad), u (rad/s), the force's generalized force (N·m) as
      OpenSim computes it (getRecordValues at a state realized to
      Velocity), at sampled (q, u) of each PASSIVE force.
"""

import os
import tempfile

import opensim as osim

import references as R

FOLDER = "so_gait"
REL = "gait10dof18musc/subject01.osim"
T0, T1, CUTOFF = 0.0, 2.5, 6.0  # walk_Setup_ID.xml
ACTUATORS = """<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
  <ForceSet name="gait10dof_Reserve_Actuators">
    <objects>
      <PointActuator name="FX">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <body>pelvis</body>
        <point>-0.034 0 0</point>
        <point_is_global>false</point_is_global>
        <direction>1 0 0</direction>
        <force_is_global>true</force_is_global>
        <optimal_force>1</optimal_force>
      </PointActuator>
      <PointActuator name="FY">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <body>pelvis</body>
        <point>-0.034 0 0</point>
        <point_is_global>false</point_is_global>
        <direction>0 1 0</direction>
        <force_is_global>true</force_is_global>
        <optimal_force>2</optimal_force>
      </PointActuator>
      <TorqueActuator name="MZ">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <bodyA>pelvis</bodyA>
        <bodyB>ground</bodyB>
        <torque_is_global>true</torque_is_global>
        <axis>0 0 1</axis>
        <optimal_force>1</optimal_force>
      </TorqueActuator>
%s    </objects>
  </ForceSet>
</OpenSimDocument>
""" % "".join(
    """      <CoordinateActuator name="%s_reserve">
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
        <coordinate>%s</coordinate>
        <optimal_force>1</optimal_force>
      </CoordinateActuator>
""" % (c, c) for c in ["hip_flexion_r", "knee_angle_r", "ankle_angle_r", "hip_flexion_l",
                       "knee_angle_l", "ankle_angle_l", "lumbar_extension"])
PASSIVE = """
        <CoordinateLimitForce name="AnkleLimitSpringDamper">
          <coordinate>ankle_angle_r</coordinate>
          <upper_stiffness>30</upper_stiffness>
          <upper_limit>5</upper_limit>
          <lower_stiffness>1</lower_stiffness>
          <lower_limit>-90</lower_limit>
          <damping>0.01</damping>
          <transition>2</transition>
        </CoordinateLimitForce>
        <SpringGeneralizedForce name="knee_l_spring">
          <coordinate>knee_angle_l</coordinate>
          <stiffness>20</stiffness>
          <rest_length>-0.5</rest_length>
          <viscosity>0.5</viscosity>
        </SpringGeneralizedForce>"""
# (q in rad, u in rad/s) sampled per force: around each limit of the ankle
# spring (its 2 deg transitions included) and across the knee's range
SAMPLES = {
    "AnkleLimitSpringDamper": [(q * 3.141592653589793 / 180, u) for q in
                               [-95, -91, -90.5, -89, 0, 4.9, 5.5, 6, 6.9, 7.5, 12, 20]
                               for u in [-2.0, 0.0, 1.5]],
    "knee_l_spring": [(q, u) for q in [-1.5, -0.5, 0.0, 0.1] for u in [-3.0, 0.0, 2.0]],
}


def with_passive(text):
    """The model file's text with PASSIVE at the end of its ForceSet."""
    k = text.rindex("</objects>", 0, text.index("</ForceSet>"))
    return text[:k] + PASSIVE + "\n" + text[k:]


def loads_copy(work):
    """subject01_walk_grf.xml with its data file's path made absolute."""
    d = os.path.join(R.DATA, "gait10dof18musc")
    with open(os.path.join(d, "subject01_walk_grf.xml")) as f:
        text = f.read()
    text = text.replace("<datafile>subject01_walk_grf.mot</datafile>",
                        "<datafile>%s</datafile>" % os.path.join(d, "subject01_walk_grf.mot"))
    path = os.path.join(work, "subject01_walk_grf.xml")
    with open(path, "w") as f:
        f.write(text)
    return path


def setup(model_file, actuators, work, name):
    """An AnalyzeTool setup file for the SO run, written into `work`."""
    tool = osim.AnalyzeTool()
    tool.setName(name)
    tool.setModelFilename(model_file)
    tool.setCoordinatesFileName(os.path.join(R.DATA, "gait10dof18musc", "subject01_walk_IK.mot"))
    tool.setLowpassCutoffFrequency(CUTOFF)
    tool.setInitialTime(T0)
    tool.setFinalTime(T1)
    tool.setExternalLoadsFileName(loads_copy(work))
    files = osim.ArrayStr()
    files.append(actuators)
    tool.setForceSetFiles(files)
    tool.setReplaceForceSet(False)
    tool.setResultsDir(work)
    tool.setOutputPrecision(17)
    so = osim.StaticOptimization()
    so.setName("StaticOptimization")
    so.setUseModelForceSet(True)
    so.setActivationExponent(2)
    so.setUseMusclePhysiology(True)
    so.setConvergenceCriterion(1e-4)
    so.setMaxIterations(100)
    tool.getAnalysisSet().cloneAndAppend(so)
    path = os.path.join(work, name + "_setup.xml")
    tool.printToXML(path)
    return path


def run(model_file, actuators, work, name):
    """Runs the SO; the activation and force storages it wrote."""
    tool = osim.AnalyzeTool(setup(model_file, actuators, work, name))
    tool.run()
    return [os.path.join(work, "%s_StaticOptimization_%s.sto" % (name, k)) for k in ["activation", "force"]]


def samples(model_file):
    """PASSIVE's generalized forces at SAMPLES."""
    model = osim.Model(model_file)
    state = model.initSystem()
    out = ["force,q,u,generalized_force"]
    for name, qu in SAMPLES.items():
        force = model.getForceSet().get(name)
        coordinate = model.getCoordinateSet().get(
            "ankle_angle_r" if name == "AnkleLimitSpringDamper" else "knee_angle_l")
        for q, u in qu:
            coordinate.setValue(state, q, False)
            coordinate.setSpeedValue(state, u)
            model.realizeVelocity(state)
            out.append(",".join([name, R.fmt(q), R.fmt(u), R.fmt(force.getRecordValues(state).get(0))]))
    return out


def inverse_dynamics(model_file, work):
    """OpenSim's ID of the trial on `model_file`: the storage it wrote."""
    tool = osim.InverseDynamicsTool()
    model = osim.Model(model_file)  # kept alive while the tool runs
    tool.setModel(model)
    tool.setCoordinatesFileName(os.path.join(R.DATA, "gait10dof18musc", "subject01_walk_IK.mot"))
    tool.setExternalLoadsFileName(loads_copy(work))
    tool.setLowpassCutoffFrequency(CUTOFF)
    tool.setStartTime(T0)
    tool.setEndTime(T1)
    exclude = osim.ArrayStr()
    exclude.append("Muscles")
    tool.setExcludedForces(exclude)
    tool.setResultsDir(work)
    tool.setOutputGenForceFileName("passive_id.sto")
    assert tool.run()
    return os.path.join(work, "passive_id.sto")


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(R.DATA, REL)
    head = R.header(REL, R.sha256(path))
    head.append("# AnalyzeTool + StaticOptimization, subject01_walk_IK.mot, subject01_walk_grf.xml, %g-%g s,"
                " %g Hz, use_muscle_physiology true, exponent 2, force_set_files gait10dof_actuators.xml"
                % (T0, T1, CUTOFF))
    files = []
    work = tempfile.mkdtemp(prefix="wmido-so-gait-")
    cwd = os.getcwd()
    os.chdir(work)  # OpenSim writes its log into the working folder
    try:
        actuators = os.path.join(out_dir, "gait10dof_actuators.xml")
        with open(actuators, "w") as f:
            f.write(ACTUATORS)
        files.append("gait10dof_actuators.xml")
        with open(path) as f:
            text = f.read()
        passive_model = os.path.join(work, "subject01_passive.osim")
        with open(passive_model, "w") as f:
            f.write(with_passive(text))
        for model_file, tag, every, note in [
            (path, "walk", 1, []),
            (passive_model, "passive", 5,
             ["# the model with the CoordinateLimitForce and SpringGeneralizedForce of ref_so_gait.PASSIVE;"
              " every fifth frame"]),
        ]:
            act, force = run(model_file, actuators, work, tag)
            for kind, storage in [("activation", act), ("force", force)]:
                name = "%s_%s.csv" % (tag, kind)
                with open(os.path.join(out_dir, name), "w") as f:
                    f.write("\n".join(head + note + R.sto_rows(storage, every)) + "\n")
                files.append(name)
        with open(os.path.join(out_dir, "passive_id.csv"), "w") as f:
            f.write("\n".join(head[:3] + ["# InverseDynamicsTool on the model with ref_so_gait.PASSIVE,"
                                          " subject01_walk_grf.xml, 6 Hz, Muscles excluded; every fifth frame"]
                              + R.sto_rows(inverse_dynamics(passive_model, work), 5)) + "\n")
        files.append("passive_id.csv")
        with open(os.path.join(out_dir, "passive_samples.csv"), "w") as f:
            f.write("\n".join(head[:3] + ["# ref_so_gait.PASSIVE's forces: getRecordValues at (q, u)"]
                              + samples(passive_model)) + "\n")
        files.append("passive_samples.csv")
    finally:
        os.chdir(cwd)
    return files
