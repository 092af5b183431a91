#!/usr/bin/env python3
"""Speed side by side (issue #17): OpenSim 4.6's static optimization tool
against wmido's on the thoracoscapular model, same motion, actuators and
frames. Not part of references.py --check.

The trial: host/tests/opensim_ref/thoracoscapular_motions/abduction.csv
(201 frames, 4 s), the reserve file
host/tests/opensim_ref/so_thoracoscapular/thoracoscapular_reserves.xml,
no filter, spline derivatives, use_muscle_physiology true, Σ a², every
frame (step_interval 1), as ref_so_thoracoscapular.py sets them up.

Timed, wall clock and CPU time (user + system: the machine is shared, and
CPU time is what load changes least), REPS repetitions each (the best and
the median printed):
- OpenSim "states": AnalyzeTool.run() with StaticOptimization on the states
  file of q and the mobilizers' speeds (the reference run: SO meets its
  constraints), model loading and the tool's setup included;
- OpenSim "coordinates": the same from the coordinates file (what a user
  runs; IPOPT stops at its 100 iterations at every frame);
- wmido SO: target/release/wmido solve --method so --criterion sumsq
  --muscle-model physiological --cutoff-hz off --derivatives spline
  --actuators FILE --plots off --quiet (the whole process: reading the
  .osim, preprocessing, solving, writing the outputs);
- wmido WMIDO_ac: the same with --method wmido (activation dynamics on,
  default window 10, step 5).

Usage: python3 opensim/time_so_thoracoscapular.py [--reps N]
(in the virtual environment with opensim; build wmido first with
cargo build --release -p wmido).
"""

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import references as R  # noqa: E402
import ref_so_thoracoscapular as S  # noqa: E402

REPS = 3
MOTION = "abduction"
WMIDO = os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(R.REPO, "target")), "release", "wmido")


def opensim_so(work, source, kind, actuators, tag):
    t = S.tool(work, tag, source, kind, actuators)
    so = osim.StaticOptimization()
    so.setName("StaticOptimization")
    so.setUseMusclePhysiology(True)
    so.setActivationExponent(2)
    so.setStepInterval(1)
    t.getAnalysisSet().cloneAndAppend(so)
    setup = os.path.join(work, tag + "_setup.xml")
    t.printToXML(setup)
    start, cpu = time.perf_counter(), time.process_time()
    osim.AnalyzeTool(setup).run()
    return time.perf_counter() - start, time.process_time() - cpu


def wmido(work, method, actuators, model, motion):
    out = os.path.join(work, "wmido-" + method)
    cmd = [WMIDO, "solve", "--model", model, "--motion", motion, "--method", method,
           "--criterion", "sumsq", "--muscle-model", "physiological", "--cutoff-hz", "off",
           "--derivatives", "spline", "--actuators", actuators, "--plots", "off", "--quiet", "--out", out]
    def children():
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    start, cpu = time.perf_counter(), children()
    subprocess.run(cmd, check=True)
    return time.perf_counter() - start, children() - cpu


def main(argv):
    reps = int(argv[argv.index("--reps") + 1]) if "--reps" in argv else REPS
    osim.Logger.setLevelString("error")
    work = tempfile.mkdtemp(prefix="wmido-time-so-")
    os.chdir(work)
    model = os.path.join(R.DATA, S.REL)
    motion_csv = os.path.join(S.MOTION_DIR, MOTION + ".csv")
    actuators = os.path.join(R.OUT, S.FOLDER, "thoracoscapular_reserves.xml")
    mot = os.path.join(work, MOTION + ".mot")
    S.write_mot(motion_csv, mot, MOTION)
    states = os.path.join(work, MOTION + "_states.sto")
    S.write_states(mot, states, MOTION)
    frames = sum(1 for l in open(motion_csv) if l[:1].isdigit())
    runs = [
        ("OpenSim SO tool, states", lambda: opensim_so(work, states, "states", actuators, "st")),
        ("OpenSim SO tool, coordinates", lambda: opensim_so(work, mot, "coordinates", actuators, "co")),
        ("wmido solve --method so", lambda: wmido(work, "so", actuators, model, motion_csv)),
        ("wmido solve --method wmido (WMIDO_ac)", lambda: wmido(work, "wmido", actuators, model, motion_csv)),
    ]
    times = {}
    for name, run in runs:
        times[name] = [run() for _ in range(reps)]
    print("thoracoscapular %s, %d frames, %d repetitions (OpenSim %s, %s)" % (
        MOTION, frames, reps, osim.GetVersion(), WMIDO))
    print("%-40s %9s %9s %11s %9s %11s" % ("run", "best s", "median s", "ms/frame", "CPU s", "CPU ms/fr"))
    med = {}
    for name, ts in times.items():
        wall, cpu = statistics.median(t[0] for t in ts), statistics.median(t[1] for t in ts)
        med[name] = (wall, cpu)
        print("%-40s %9.3f %9.3f %11.3f %9.3f %11.3f" % (
            name, min(t[0] for t in ts), wall, 1e3 * wall / frames, cpu, 1e3 * cpu / frames))
    so = med["wmido solve --method so"]
    for name in ["OpenSim SO tool, states", "OpenSim SO tool, coordinates"]:
        print("ratio %s / wmido SO: %.0f× wall, %.0f× CPU" % (name, med[name][0] / so[0], med[name][1] / so[1]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
