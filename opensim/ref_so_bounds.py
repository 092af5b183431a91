"""OpenSim's arm26 bounds case: StaticOptimization with min_control 0.01.

arm26 with min_control set to 0.01 on every muscle (max_control stays 1),
run by OpenSim's AnalyzeTool with the StaticOptimization analysis of
../shared/opensim/arm26/arm26_Setup_StaticOptimization.xml (its motion, its
6 Hz low-pass of the coordinates, activation exponent 2), once with
use_muscle_physiology true and once false. Writes, under
host/tests/opensim_ref/so_bounds/:

  physiological_activation.csv, physiological_force.csv,
  ideal_activation.csv, ideal_force.csv
      time (s), then every muscle's activation (dimensionless) or force (N)
      at each of the analysis' frames, as StaticOptimization stores them.
  arm26_actuators.xml
      an actuator file (ACTUATORS below: a CoordinateActuator on the
      shoulder, a TorqueActuator about the elbow's axis, a PointActuator at
      the hand), the input of the next run, written here for the tests'
      `--actuators`.
  actuators_activation.csv, actuators_force.csv
      the same bounded model with that file as the AnalyzeTool's
      force_set_files (appended to the model's forces),
      use_muscle_physiology true: muscles' and actuators' controls and
      forces (N, N·m).
"""

import os
import tempfile

import opensim as osim

import references as R

FOLDER = "so_bounds"
REL = "arm26/arm26.osim"
SETUP = "arm26/arm26_Setup_StaticOptimization.xml"
MIN_CONTROL = 0.01
# the elbow's rotation axis (r_elbow rotation1, the same in both bodies'
# frames: the joint rotates about it and its frames are not rotated)
ACTUATORS = """<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
  <ForceSet name="arm26_actuators">
    <objects>
      <CoordinateActuator name="shoulder_reserve">
        <coordinate>r_shoulder_elev</coordinate>
        <optimal_force>30</optimal_force>
        <min_control>-Inf</min_control>
        <max_control>Inf</max_control>
      </CoordinateActuator>
      <TorqueActuator name="elbow_motor">
        <bodyA>r_ulna_radius_hand</bodyA>
        <bodyB>r_humerus</bodyB>
        <axis>0.049400010000000001 0.036600010000000002 0.99810825000000003</axis>
        <torque_is_global>false</torque_is_global>
        <optimal_force>20</optimal_force>
        <min_control>-0.03</min_control>
        <max_control>0.03</max_control>
      </TorqueActuator>
      <PointActuator name="hand_push">
        <body>r_ulna_radius_hand</body>
        <point>0 -0.3 0</point>
        <point_is_global>false</point_is_global>
        <direction>0 1 0</direction>
        <force_is_global>true</force_is_global>
        <optimal_force>50</optimal_force>
      </PointActuator>
      <PointActuator name="unused">
        <appliesForce>false</appliesForce>
        <body>r_humerus</body>
      </PointActuator>
    </objects>
  </ForceSet>
</OpenSimDocument>
"""


def run(physiological, work, actuators=None):
    model = osim.Model(os.path.join(R.DATA, REL))
    ms = model.getMuscles()
    for i in range(ms.getSize()):
        ms.get(i).setMinControl(MIN_CONTROL)
    model_file = os.path.join(work, "arm26_bounds.osim")
    model.printToXML(model_file)
    setup = osim.AnalyzeTool(os.path.join(R.DATA, SETUP), False)
    setup.setModelFilename(model_file)
    setup.setCoordinatesFileName(os.path.join(R.DATA, "arm26", "arm26_InverseKinematics.mot"))
    setup.setResultsDir(work)
    if actuators:
        files = osim.ArrayStr()
        files.append(actuators)
        setup.setForceSetFiles(files)
        setup.setReplaceForceSet(False)
    setup.setOutputPrecision(17)
    so = osim.StaticOptimization.safeDownCast(setup.getAnalysisSet().get("StaticOptimization"))
    so.setUseMusclePhysiology(physiological)
    setup_file = os.path.join(work, "setup.xml")
    setup.printToXML(setup_file)
    tool = osim.AnalyzeTool(setup_file)
    tool.run()
    return [os.path.join(work, "arm26_StaticOptimization_%s.sto" % k) for k in ["activation", "force"]]


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    head = R.header(REL, R.sha256(os.path.join(R.DATA, REL)))
    head.append("# every muscle's min_control set to %s; AnalyzeTool with ../shared/opensim/%s" % (MIN_CONTROL, SETUP))
    files = []
    work = tempfile.mkdtemp(prefix="wmido-so-bounds-")
    cwd = os.getcwd()
    os.chdir(work)  # OpenSim writes its log into the working folder
    try:
        actuators = os.path.join(out_dir, "arm26_actuators.xml")
        with open(actuators, "w") as f:
            f.write(ACTUATORS)
        files.append("arm26_actuators.xml")
        for physiological, tag, extra in [
            (True, "physiological", None),
            (False, "ideal", None),
            (True, "actuators", actuators),
        ]:
            act, force = run(physiological, work, extra)
            for kind, storage in [("activation", act), ("force", force)]:
                name = "%s_%s.csv" % (tag, kind)
                with open(os.path.join(out_dir, name), "w") as f:
                    f.write("\n".join(head + ["# use_muscle_physiology %s%s" % (str(physiological).lower(), ", force_set_files arm26_actuators.xml" if extra else "")] + R.sto_rows(storage)) + "\n")
                files.append(name)
    finally:
        os.chdir(cwd)
    return files
