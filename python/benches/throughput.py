"""Trials per minute of one 16-trial manifest four ways, in one run,
alternating: `wmido batch --jobs 1`, `wmido batch --jobs 2`, the trials one
by one in Python (`wmido.dask.run_serial`) and on a Dask LocalCluster of 2
worker processes (`wmido.dask.run`; the cluster started before the clock).

The manifest is BENCHMARKS.md §6's: the 16 trials of host/tests/batch.rs
(`sixteen()`), each into a fresh folder per run.

    python python/benches/throughput.py target/release/wmido [repeats]
"""

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import wmido.dask

REPO = Path(__file__).resolve().parents[2]
ARM2D = REPO / "models" / "arm2d"

# host/tests/batch.rs, sixteen(): (name, options); plots off unless given
SIXTEEN = [
    ("default-so", dict(method="so")),
    ("default-mso", dict(method="mso")),
    ("default-so-sumsq-ideal", dict(method="so", criterion="sumsq", **{"muscle-model": "ideal"})),
    ("so", dict(method="so")),
    ("so-j2", dict(method="so", criterion="j2")),
    ("so-reserves", dict(method="so", reserves="50")),
    ("so-spline-unfiltered", dict(method="so", **{"cutoff-hz": "off", "derivatives": "spline"})),
    ("mso", dict(method="mso")),
    ("mso-j2", dict(method="mso", criterion="j2")),
    ("mso-plots", dict(method="mso", plots="on")),
    ("eid", dict(method="eid")),
    ("eid-no-ad", dict(method="eid", **{"activation-dynamics": "off"})),
    ("wmido", dict(method="wmido")),
    ("wmido-8-4", dict(method="wmido", window="8", step="4")),
    ("wmido-6-6-j2", dict(method="wmido", window="6", step="6", criterion="j2")),
    ("wmido-physiological", dict(method="wmido", criterion="sumsq", **{"muscle-model": "physiological"})),
]
COLUMNS = ["model", "method", "window", "step", "criterion", "activation-dynamics", "plots",
           "reserves", "muscle-model", "cutoff-hz", "derivatives", "out"]


def manifest(path: Path):
    rows = ["# the 16 trials", ",".join(COLUMNS)]
    for name, opts in SIXTEEN:
        cells = []
        for c in COLUMNS:
            if c == "model":
                cells.append("" if name.startswith("default") else str(ARM2D))
            elif c == "out":
                cells.append(f"out/{name}")
            elif c == "plots":
                cells.append(opts.get("plots", "off"))
            else:
                cells.append(opts.get(c, ""))
        rows.append(",".join(cells))
    path.write_text("\n".join(rows) + "\n")


def main():
    binary = sys.argv[1]
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    from distributed import Client, LocalCluster

    work = Path(tempfile.mkdtemp(prefix="wmido-throughput-"))
    m = work / "sixteen.csv"
    manifest(m)
    trials = wmido.dask.read_manifest(m)
    t = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    client.run(lambda: __import__("wmido"))
    startup = time.perf_counter() - t

    def fresh():
        shutil.rmtree(work / "out", ignore_errors=True)

    def batch(jobs):
        fresh()
        subprocess.run([binary, "batch", "--quiet", "--jobs", str(jobs), str(m)], check=True)

    def serial():
        fresh()
        assert {o["status"] for o in wmido.dask.run_serial(trials)} == {"solved"}

    def dask2():
        fresh()
        assert {o["status"] for o in wmido.dask.run(trials, client)} == {"solved"}

    runs = {"wmido batch --jobs 1": lambda: batch(1), "wmido batch --jobs 2": lambda: batch(2),
            "Python, serial (run_serial)": serial, "Dask, 2 worker processes": dask2}
    def workers_cpu():
        return sum(sum(t[:2]) for t in client.run(os.times).values())

    walls = {k: [] for k in runs}
    cpu = {k: [] for k in runs}
    for _ in range(repeats):
        for name, f in runs.items():
            w0 = workers_cpu()
            c0, t0 = os.times(), time.perf_counter()
            f()
            t1, c1 = time.perf_counter(), os.times()
            walls[name].append(t1 - t0)
            # this process and its waited-for children, and the workers
            cpu[name].append(sum(c1[:4]) - sum(c0[:4]) + workers_cpu() - w0)
    print(f"Dask LocalCluster start (2 processes, wmido imported): {startup:.2f} s")
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    print("| run | wall, s | trials / min | CPU (user + sys), s |")
    print("|---|---|---|---|")
    for name in runs:
        w = statistics.median(walls[name])
        c = statistics.median(cpu[name])
        print(f"| {name} | {', '.join(f'{x:.2f}' for x in walls[name])} | {16 / w * 60:.0f} | {c:.2f} |")
    client.close()
    cluster.close()
    shutil.rmtree(work)


if __name__ == "__main__":
    main()
