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
"""

import os
import tempfile

import opensim as osim

import references as R

FOLDER = "so_bounds"
REL = "arm26/arm26.osim"
SETUP = "arm26/arm26_Setup_StaticOptimization.xml"
MIN_CONTROL = 0.01


def run(physiological, work):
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
    setup.setOutputPrecision(17)
    so = osim.StaticOptimization.safeDownCast(setup.getAnalysisSet().get("StaticOptimization"))
    so.setUseMusclePhysiology(physiological)
    setup_file = os.path.join(work, "setup.xml")
    setup.printToXML(setup_file)
    tool = osim.AnalyzeTool(setup_file)
    tool.run()
    return [os.path.join(work, "arm26_StaticOptimization_%s.sto" % k) for k in ["activation", "force"]]


def rows(sto):
    """The labels and rows of the .sto file OpenSim wrote (17 digits)."""
    with open(sto) as f:
        lines = f.read().splitlines()
    start = lines.index("endheader") + 1
    out = [",".join(lines[start].split())]
    for line in lines[start + 1:]:
        if line.strip():
            out.append(",".join(R.fmt(float(v)) for v in line.split()))
    return out


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    head = R.header(REL, R.sha256(os.path.join(R.DATA, REL)))
    head.append("# every muscle's min_control set to %s; AnalyzeTool with ../shared/opensim/%s" % (MIN_CONTROL, SETUP))
    files = []
    work = tempfile.mkdtemp(prefix="wmido-so-bounds-")
    cwd = os.getcwd()
    os.chdir(work)  # OpenSim writes its log into the working folder
    try:
        for physiological, tag in [(True, "physiological"), (False, "ideal")]:
            act, force = run(physiological, work)
            for kind, storage in [("activation", act), ("force", force)]:
                name = "%s_%s.csv" % (tag, kind)
                with open(os.path.join(out_dir, name), "w") as f:
                    f.write("\n".join(head + ["# use_muscle_physiology %s" % str(physiological).lower()] + rows(storage)) + "\n")
                files.append(name)
    finally:
        os.chdir(cwd)
    return files
