"""A solve in a subprocess: Ctrl-C stops it with KeyboardInterrupt and
nothing written; a closed stdout or stderr does not break it."""

import os
import signal
import subprocess
import sys
import time

from conftest import ARM2D, REPO

# the default model's WMIDO run: about 9 s on the CI machine
LONG = """
import sys, time, wmido
out = sys.argv[1]
print("started", flush=True)
t = time.time()
try:
    wmido.solve(method="wmido", plots=False, out=out)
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
        "try:\n    wmido.solve(method='wmido', plots=False)\nexcept KeyboardInterrupt:\n    pass\n"
        f"r = wmido.solve(r'{ARM2D}', method='so', plots=False)\n"
        "print(r.summary['frames'], r.summary['interrupted'])\n"
    )
    r = subprocess.run([sys.executable, "-c", again], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.split() == ["301", "False"], r.stdout + r.stderr


# a solve whose notes would go to stderr (quiet off), its answer on the fd
# given as the second argument
SOLVE = (
    "import os, sys, wmido\n"
    "CLOSE\n"
    f"r = wmido.solve(r'{ARM2D}', method='mso', out=sys.argv[1])\n"
    "os.write(int(sys.argv[2]), f\"{r.summary['frames']}\\n\".encode())\n"
)


def test_closed_stdout_and_stderr(tmp_path):
    for k, (close, popen) in enumerate([
        ("os.close(1)", {}),
        ("os.close(1); os.close(2)", {}),
        ("", dict(stdout=subprocess.PIPE, stderr=subprocess.PIPE)),
    ]):
        d = tmp_path / str(k)
        d.mkdir()
        src = SOLVE.replace("CLOSE", close)
        r_fd, w_fd = os.pipe()
        p = subprocess.Popen([sys.executable, "-c", src, str(d / "out"), str(w_fd)],
                             pass_fds=(w_fd,), **popen)
        os.close(w_fd)
        if popen:
            # the reader goes away at once: writes to stdout/stderr fail
            p.stdout.close()
            p.stderr.close()
        assert p.wait(timeout=120) == 0, close
        with os.fdopen(r_fd) as f:
            assert f.read().strip() == "301", close
        assert (d / "out" / "summary.json").is_file()
