"""wmido.dask: 8 trials on a LocalCluster of 2 worker processes give the
serial run's files byte for byte; a rerun skips them; a manifest is read as
`wmido batch` reads it; the Slurm array script's shards are the whole."""

import os
import subprocess

import pytest

import wmido
import wmido.dask
from conftest import ARM2D, REPO, assert_same_folders, folder

# the default recording's SO and arm2d under every method, several options
TRIALS = [
    dict(method="so", plots=False),
    dict(model=ARM2D, method="so", criterion="j2", plots=False),
    dict(model=ARM2D, method="so", reserves=50.0, plots=False),
    dict(model=ARM2D, method="mso", plots=False),
    dict(model=ARM2D, method="eid", activation_dynamics=False, plots=False),
    dict(model=ARM2D, method="wmido", plots=False),
    dict(model=ARM2D, method="wmido", window=8, step=4, criterion="j2", plots=False),
    dict(model=ARM2D, method="mso", cutoff_hz=None, derivatives="spline"),
]


def _trials(root):
    return [dict(t, out=str(root / f"t{k}")) for k, t in enumerate(TRIALS)]


def test_local_cluster_equals_serial(tmp_path):
    distributed = pytest.importorskip("distributed")
    serial = wmido.dask.run_serial(_trials(tmp_path / "serial"))
    assert [o["status"] for o in serial] == ["solved"] * 8, serial
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        outcomes = wmido.dask.run(_trials(tmp_path / "dask"), client)
        assert [o["status"] for o in outcomes] == ["solved"] * 8, outcomes
        # two worker processes, neither this one
        pids = set(client.run(os.getpid).values())
        assert len(pids) == 2 and os.getpid() not in pids
        assert [o["summary"]["frames"] for o in outcomes] == [701] + [301] * 7
        again = wmido.dask.run(_trials(tmp_path / "dask"), client)
        assert [o["status"] for o in again] == ["skipped"] * 8
    for k in range(8):
        assert_same_folders(tmp_path / "serial" / f"t{k}", tmp_path / "dask" / f"t{k}")


def test_failed_trial_goes_on(tmp_path):
    trials = [dict(model=str(tmp_path / "nothing"), out=str(tmp_path / "a")),
              dict(model=ARM2D, method="so", plots=False, out=str(tmp_path / "b"))]
    o = wmido.dask.run_serial(trials)
    assert o[0]["status"] == "failed" and "no such model file or folder" in o[0]["error"]
    assert o[1]["status"] == "solved" and not (tmp_path / "a").exists()


MANIFEST = """# a cohort
model,motion,method,window,step,criterion,plots,cutoff_hz,out
{arm2d},,so,,,sumsq,off,off,out/so
{arm2d},,wmido,8,4,,off,,out/wmido
{arm2d},,mso,,,j2,off,,out/mso-j2

{arm2d},,eid,,,,off,,out/eid
"""


def test_manifest_as_batch_reads_it(tmp_path, wmido_bin):
    m = tmp_path / "cohort.csv"
    m.write_text(MANIFEST.format(arm2d=ARM2D))
    trials = wmido.dask.read_manifest(m)
    assert [t["line"] for t in trials] == [3, 4, 5, 7]
    assert trials[0] == dict(line=3, model=str(ARM2D), method="so", criterion="sumsq",
                             plots=False, cutoff_hz=None, out=str(tmp_path / "out/so"))
    assert trials[1]["window"] == 8 and trials[1]["step"] == 4
    # Python's folders equal `wmido batch`'s
    py = [dict(t, out=t["out"].replace("/out/", "/py/")) for t in trials]
    assert all(o["status"] == "solved" for o in wmido.dask.run_serial(py))
    r = subprocess.run([str(wmido_bin), "batch", str(m), "--jobs", "2", "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for t, p in zip(trials, py):
        assert_same_folders(t["out"], p["out"])
    # the batch's folders are complete for Python too
    assert {o["status"] for o in wmido.dask.run_serial(trials)} == {"skipped"}
    bad = tmp_path / "bad.csv"
    bad.write_text("method,window,out\nwmido,ten,x\n")
    with pytest.raises(wmido.WmidoError, match=r"bad.csv: line 2: field `window`: "):
        wmido.dask.read_manifest(bad)
    bad.write_text("method,out\nfast,x\n")
    with pytest.raises(wmido.WmidoError, match=r"bad.csv: line 2: invalid value 'fast' for method"):
        wmido.dask.read_manifest(bad)


def test_slurm_array_shards_are_the_whole(tmp_path, wmido_bin):
    m = tmp_path / "cohort.csv"
    m.write_text(MANIFEST.format(arm2d=ARM2D))
    script = REPO / "examples" / "slurm" / "wmido_array.sh"
    for task in (0, 1):
        env = dict(os.environ, WMIDO=str(wmido_bin), SLURM_ARRAY_TASK_ID=str(task),
                   SLURM_ARRAY_TASK_MIN="0", SLURM_ARRAY_TASK_COUNT="2",
                   SLURM_CPUS_PER_TASK="1")
        r = subprocess.run(["bash", str(script), str(m)], env=env, capture_output=True, text=True)
        assert r.returncode == 0, r.stdout + r.stderr
        assert (tmp_path / f"batch_summary.{task + 1}-of-2.csv").is_file()
    # shard 1 has lines 3 and 5, shard 2 lines 4 and 7: together all four
    for name in ("so", "wmido", "mso-j2", "eid"):
        assert (tmp_path / "out" / name / "summary.json").is_file(), name
