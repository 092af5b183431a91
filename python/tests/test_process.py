"""Processes and threads: Ctrl-C stops a solve with KeyboardInterrupt and
nothing written; a closed stdout or stderr does not break it; the GIL is
released while solving."""

import os
import signal
import subprocess
import sys
import time

from conftest import ARM2D, REPO

# the default model's WMIDO run on the reference solver (clarabel, ~0.17 s
# a window, ~25 s in all): long enough to be stopped in the march (the
# core's own run, ~1 s since #18's active set, may end before the signal)
LONG = """
import sys, time, wmido
out = sys.argv[1]
print("started", flush=True)
t = time.time()
try:
    wmido.solve(method="wmido", solver="clarabel", plots=False, out=out)
except KeyboardInterrupt:
    print(f"interrupted after {time.time() - t:.2f} s", flush=True)
    sys.exit(130)
print("finished", flush=True)
"""


def test_ctrl_c_stops_a_solve(tmp_path):
    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-c", LONG, str(out)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, cwd=REPO)
    assert p.stdout.readline().strip() == "started"
    time.sleep(2.0)  # in the march by now
    t = time.time()
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 130, stdout + stderr
    assert "interrupted after" in stdout, stdout + stderr
    # stopped between windows, well before the end
    assert time.time() - t < 3.0
    assert "panic" not in stderr, stderr
    assert not out.exists(), "nothing written"
    # the flag is cleared: the next solve in the process runs
    again = (
        "import signal, threading, wmido\n"
        "threading.Timer(0.5, lambda: signal.raise_signal(signal.SIGINT)).start()\n"
        "try:\n    wmido.solve(method='wmido', solver='clarabel', plots=False)\n"
        "except KeyboardInterrupt:\n    pass\n"
        f"r = wmido.solve(r'{ARM2D}', method='so', plots=False)\n"
        "print(r.summary['frames'], r.summary['interrupted'])\n"
    )
    r = subprocess.run([sys.executable, "-c", again], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.split() == ["301", "False"], r.stdout + r.stderr


# a solve that prints a note on stderr (the .mot has no inDegrees line),
# its frame count on the fd given as the third argument
SOLVE = (
    "import os, sys, wmido\n"
    "CLOSE\n"
    f"r = wmido.solve(r'{ARM2D}', sys.argv[2], method='mso', out=sys.argv[1])\n"
    "os.write(int(sys.argv[3]), f\"{r.summary['frames']}\\n\".encode())\n"
)


def _mot_without_in_degrees(path):
    """arm2d's motion as OpenSim storage without an inDegrees line."""
    rows = [l for l in (ARM2D / "abduction.csv").read_text().splitlines() if not l.startswith("#")]
    head = ["arm2d", "version=1", f"nRows={len(rows) - 1}", "nColumns=3", "endheader"]
    path.write_text("\n".join(head + [r.replace(",", "\t") for r in rows]) + "\n")


def test_closed_stdout_and_stderr(tmp_path):
    mot = tmp_path / "abduction.mot"
    _mot_without_in_degrees(mot)
    r = subprocess.run([sys.executable, "-c", SOLVE.replace("CLOSE", ""), str(tmp_path / "o"),
                        str(mot), "1"], capture_output=True, text=True, timeout=120)
    assert r.stdout.strip() == "301" and "no inDegrees line" in r.stderr, r.stdout + r.stderr
    for k, (close, popen) in enumerate([
        ("os.close(1)", {}),
        ("os.close(1); os.close(2)", {}),
        ("", dict(stdout=subprocess.PIPE, stderr=subprocess.PIPE)),
    ]):
        d = tmp_path / str(k)
        d.mkdir()
        r_fd, w_fd = os.pipe()
        p = subprocess.Popen([sys.executable, "-c", SOLVE.replace("CLOSE", close),
                              str(d / "out"), str(mot), str(w_fd)], pass_fds=(w_fd,), **popen)
        os.close(w_fd)
        if popen:
            # the reader goes away at once: writes to stdout/stderr fail
            p.stdout.close()
            p.stderr.close()
        assert p.wait(timeout=120) == 0, close
        with os.fdopen(r_fd) as f:
            assert f.read().strip() == "301", close
        assert (d / "out" / "summary.json").is_file()


def test_the_gil_is_released_while_solving():
    """Python runs while a solve works on another thread, and solves on two
    threads at once give the serial results."""
    import threading

    import numpy as np

    import wmido

    done = threading.Event()
    results = {}

    def solve(key, **kw):
        results[key] = wmido.solve(ARM2D, plots=False, quiet=True, **kw)

    t = threading.Thread(target=lambda: (solve("a", method="wmido"), done.set()))
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    # the solve takes a few hundred ms: the loop ran all along (with the GIL
    # held it would not have run at all until the end)
    assert ticks > 20, ticks
    threads = [threading.Thread(target=solve, args=(k,), kwargs=dict(method=m))
               for k, m in (("b", "wmido"), ("c", "mso"))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    # summary.json holds the wall time
    assert all(results["b"].files[n] == results["a"].files[n]
               for n in results["a"].files if n != "summary.json")
    serial = wmido.solve(ARM2D, method="mso", plots=False, quiet=True)
    assert np.array_equal(results["c"].muscle_forces, serial.muscle_forces)
    assert all(results["c"].files[n] == serial.files[n] for n in serial.files if n != "summary.json")
