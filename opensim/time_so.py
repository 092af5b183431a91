"""Speed side by side: OpenSim's SO tool and `wmido solve --method so` on
gait10dof18musc's walking trial (issue #17, last Prove item).

Not part of references.py --check (timings change from run to run). Runs,
in one process, REPS times each:

  OpenSim 4.6: AnalyzeTool + StaticOptimization as opensim/ref_so_gait.py
      sets it up (subject01.osim, subject01_walk_IK.mot, 0-2.5 s, 6 Hz,
      the ground reactions, host/tests/opensim_ref/so_gait/
      gait10dof_actuators.xml, use_muscle_physiology true, exponent 2),
      timed from the tool's construction from its setup file (which loads
      the model) to the end of run(); Python's start and the import of
      opensim not counted.
  wmido SO: target/release/wmido solve --method so --criterion sumsq
      --muscle-model physiological --derivatives spline (6 Hz default)
      with the same model, motion, loads and actuator file, --plots off
      --quiet: the whole process (reading, preparation, the solve, the
      output files).
  wmido WMIDO_ac: the same with --method wmido (k 10, l 5, activation
      dynamics on, the defaults).

Prints frames, wall seconds (median and the three), ms per frame and the
ratio to OpenSim's median, the same for CPU seconds (user + system: on a
shared machine the fairer measure), and where the wall time went. Usage (from the repository, after `cargo build
--release -p wmido`; WMIDO_BIN overrides the binary's path):

  target/opensim-venv/bin/python opensim/time_so.py
"""

import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import opensim as osim

import references as R
import ref_so_gait as G

REPS = 3


def opensim_seconds(work):
    setup = G.setup(os.path.join(R.DATA, G.REL), ACTUATORS, work, "timed")
    start, cpu = time.perf_counter(), time.process_time()
    tool = osim.AnalyzeTool(setup)
    loaded = time.perf_counter()
    tool.run()
    seconds = time.perf_counter() - start
    CPU.setdefault("OpenSim SO tool", []).append(time.process_time() - cpu)
    PARTS.setdefault("OpenSim SO tool", []).append("load %.3f s + run %.3f s" % (loaded - start, seconds - (loaded - start)))
    with open(os.path.join(work, "timed_StaticOptimization_activation.sto")) as f:
        lines = f.read().splitlines()
    frames = len([x for x in lines[lines.index("endheader") + 2:] if x.strip()])
    return seconds, frames


def wmido_seconds(binary, method, work):
    d = os.path.join(R.DATA, "gait10dof18musc")
    out = os.path.join(work, "wmido-" + method)
    cmd = [binary, "solve", "--model", os.path.join(d, "subject01.osim"),
           "--motion", os.path.join(d, "subject01_walk_IK.mot"),
           "--external-loads", os.path.join(d, "subject01_walk_grf.xml"),
           "--actuators", ACTUATORS, "--method", method, "--criterion", "sumsq",
           "--muscle-model", "physiological", "--derivatives", "spline",
           "--plots", "off", "--quiet", "--out", out]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    run = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    CPU.setdefault(method, []).append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    if run.returncode != 0:
        return None, run.stderr.strip().splitlines()[-1:]
    with open(os.path.join(out, "activations.csv")) as f:
        frames = len(f.read().splitlines()) - 1
    with open(os.path.join(out, "summary.json")) as f:
        PARTS.setdefault("wmido " + method, []).append("solve %.3f s" % json.load(f)["wall_seconds"])
    return seconds, frames


ACTUATORS = os.path.join(R.OUT, G.FOLDER, "gait10dof_actuators.xml")
# per run: where the time went (OpenSim: the tool's construction, which
# loads the model, and its run; wmido: summary.json's wall_seconds)
PARTS = {}
# per run: CPU seconds (user + system) of the OpenSim process during the
# tool's construction and run, of the wmido process
CPU = {}


def main():
    osim.Logger.setLevelString("error")
    binary = os.environ.get("WMIDO_BIN", os.path.join(R.REPO, "target", "release", "wmido"))
    work = tempfile.mkdtemp(prefix="wmido-time-so-")
    cwd = os.getcwd()
    os.chdir(work)  # OpenSim writes its log into the working folder
    results = []
    try:
        for name, job in [
            ("OpenSim SO tool", lambda: opensim_seconds(work)),
            ("wmido SO", lambda: wmido_seconds(binary, "so", work)),
            ("wmido WMIDO_ac (k 10, l 5)", lambda: wmido_seconds(binary, "wmido", work)),
        ]:
            runs = [job() for _ in range(REPS)]
            if any(s is None for s, _ in runs):
                results.append((name, None, runs))
                continue
            frames = {f for _, f in runs}
            assert len(frames) == 1, (name, frames)
            results.append((name, frames.pop(), [s for s, _ in runs]))
    finally:
        os.chdir(cwd)
        shutil.rmtree(work, ignore_errors=True)
    print("OpenSim %s; %s; gait10dof18musc walking trial, %d runs each" % (osim.GetVersion(), binary, REPS))
    cpus = list(CPU.values())
    base = statistics.median(results[0][2])
    base_cpu = statistics.median(cpus[0])
    print("| run | frames | wall s (median; each) | wall ms/frame | OpenSim / this, wall"
          " | CPU s (median) | CPU ms/frame | OpenSim / this, CPU |")
    print("|---|---|---|---|---|---|---|---|")
    for (name, frames, seconds), cpu in zip(results, cpus):
        if frames is None:
            print("| %s | did not solve: %s | | | | | | |" % (name, seconds))
            continue
        m, c = statistics.median(seconds), statistics.median(cpu)
        print("| %s | %d | %.3f; %s | %.2f | %.1f× | %.3f | %.3f | %.1f× |" % (
            name, frames, m, ", ".join("%.3f" % x for x in seconds), 1e3 * m / frames, base / m,
            c, 1e3 * c / frames, base_cpu / c))
    for name, parts in PARTS.items():
        print("%s: %s" % (name, "; ".join(parts)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
