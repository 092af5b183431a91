"""OpenSim's MuscleAnalysis along a recorded motion (issue #16 item 7):
the muscle-tendon length and the moment arm about every coordinate of
every muscle at every frame, from OpenSim's own AnalyzeTool (coordinates
unfiltered, as wmido muscle-analysis by default), for what
`wmido muscle-analysis` writes.

Writes host/tests/opensim_ref/muscle_analysis/<model>_Length.csv and
<model>_MomentArm_<coordinate>.csv: columns time and the muscles, 17
significant digits, the header of references.py. Called by references.py
(EXTRA)."""

import os
import tempfile

import opensim as osim

import references as R

FOLDER = "muscle_analysis"

# (name, model under DATA, motion under DATA, first and last time)
TRIALS = [
    ("arm26", "arm26/arm26.osim", "arm26/arm26_InverseKinematics.mot", 0.0, 1.0),
]

SETUP = """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <AnalyzeTool name="{name}">
    <model_file>{model}</model_file>
    <results_directory>{out}</results_directory>
    <initial_time>{t0}</initial_time>
    <final_time>{t1}</final_time>
    <output_precision>17</output_precision>
    <AnalysisSet name="Analyses"><objects>
      <MuscleAnalysis name="MuscleAnalysis">
        <on>true</on>
        <step_interval>1</step_interval>
        <muscle_list>all</muscle_list>
        <moment_arm_coordinate_list>all</moment_arm_coordinate_list>
        <compute_moments>true</compute_moments>
      </MuscleAnalysis>
    </objects></AnalysisSet>
    <coordinates_file>{motion}</coordinates_file>
    <lowpass_cutoff_frequency_for_coordinates>-1</lowpass_cutoff_frequency_for_coordinates>
  </AnalyzeTool>
</OpenSimDocument>
"""


def read_sto(path):
    """Column labels and rows of numbers of an OpenSim .sto."""
    with open(path) as f:
        lines = f.read().splitlines()
    k = next(i for i, l in enumerate(lines) if l.strip() == "endheader")
    labels = lines[k + 1].split("\t")
    rows = [[float(x) for x in l.split()] for l in lines[k + 2:] if l.strip()]
    return labels, rows


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    written = []
    for name, rel_model, rel_motion, t0, t1 in TRIALS:
        model = os.path.join(R.DATA, rel_model)
        motion = os.path.join(R.DATA, rel_motion)
        head = R.header(rel_model, R.sha256(model))
        head.insert(2, "# motion ../shared/opensim/%s sha256 %s; OpenSim AnalyzeTool + MuscleAnalysis, coordinates unfiltered"
                    % (rel_motion, R.sha256(motion)))
        tmp = tempfile.mkdtemp(prefix="wmido-ma-")
        setup = os.path.join(tmp, "setup.xml")
        with open(setup, "w") as f:
            f.write(SETUP.format(name=name, model=model, out=tmp, t0=t0, t1=t1, motion=motion))
        osim.AnalyzeTool(setup).run()
        prefix = "%s_MuscleAnalysis_" % name
        tables = sorted(f[len(prefix):-4] for f in os.listdir(tmp)
                        if f.startswith(prefix) and (f.endswith("_Length.sto") or "_MomentArm_" in f or f == prefix + "Length.sto"))
        for table in tables:
            labels, rows = read_sto(os.path.join(tmp, prefix + table + ".sto"))
            fname = "%s_%s.csv" % (name, table)
            with open(os.path.join(out_dir, fname), "w") as fh:
                fh.write("\n".join(head + [",".join(labels)] + [",".join(R.fmt(x) for x in r) for r in rows]) + "\n")
            written.append(fname)
    return written
