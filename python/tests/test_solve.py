"""wmido.solve against the command line: the same files byte for byte, the
arrays the CSV's values, DataFrames with the CSV's columns, array motions
equal to file motions, errors naming the file and line."""

import json

import numpy as np
import pandas as pd
import pytest

import wmido
from conftest import ARM2D, assert_same_folders, folder, run_cli

MOTION = ARM2D / "abduction.csv"

# (CLI arguments, wmido.solve keywords): arm2d under MSO, WMIDO with its
# plots, the default model under SO
CASES = {
    "arm2d-mso": (["--model", ARM2D, "--method", "mso", "--plots", "off"],
                  dict(model=ARM2D, method="mso", plots=False)),
    "arm2d-wmido-plots": (["--model", ARM2D, "--window", "8", "--step", "4"],
                          dict(model=ARM2D, window=8, step=4)),
    "default-so-sumsq": (["--method", "so", "--criterion", "sumsq", "--plots", "off"],
                         dict(method="so", criterion="sumsq", plots=False)),
    # EID_ac with its window store in memory against the CLI's default
    # (a temporary file): the same files (issue #18)
    "arm2d-eid-store": (["--model", ARM2D, "--method", "eid", "--plots", "off"],
                        dict(model=ARM2D, method="eid", plots=False, store="memory")),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_files_equal_the_cli(case, wmido_bin, tmp_path):
    args, kw = CASES[case]
    run_cli(wmido_bin, "solve", *args, "--out", tmp_path / "cli", "--quiet")
    r = wmido.solve(**kw, quiet=True)
    names = r.write(tmp_path / "py")
    assert sorted(names) == sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert_same_folders(tmp_path / "cli", tmp_path / "py")
    # the arrays are the CLI's CSV values, parsed
    for t in wmido.TABLES:
        cli = np.loadtxt(tmp_path / "cli" / f"{t}.csv", delimiter=",", skiprows=1, ndmin=2)
        assert np.array_equal(r.table(t), cli), t
    s = json.loads((tmp_path / "cli" / "summary.json").read_text())
    for k in ("method", "criterion", "frames", "windows", "total_cost", "peak_gh_force_n"):
        assert r.summary[k] == s[k], k


def test_arrays_and_dataframes(tmp_path):
    r = wmido.solve(ARM2D, method="so", plots=False, quiet=True)
    n = r.summary["frames"]
    assert n == 301 and r.time.shape == (n,)
    assert r.bundles == ["deltoid", "supraspinatus", "pectoralis", "biceps", "brachialis",
                         "triceps_lateral", "triceps_long", "teres"]
    for a in (r.activations, r.excitations, r.muscle_forces):
        assert a.shape == (n, 8)
    assert r.reaction_labels[-3:] == ["status", "iterations", "window"]
    assert r.gh_force.shape == (n, 10)
    assert np.array_equal(r.gh_force[:, 0], r.reactions[:, r.reaction_labels.index("gh_magnitude")])
    assert (r.status == 0).all() and (r.iterations > 0).all()
    assert np.array_equal(r.window, np.arange(n))  # SO: a window per frame
    r.write(tmp_path)
    frames = {"activations": r.activations_df(), "excitations": r.excitations_df(),
              "muscle_forces": r.muscle_forces_df(), "reactions": r.reactions_df()}
    for t, df in frames.items():
        csv = pd.read_csv(tmp_path / f"{t}.csv")
        assert list(df.columns) == list(csv.columns) == r.columns(t)
        assert list(df.columns[:1]) == ["time"]
        pd.testing.assert_frame_equal(df, csv, check_exact=True)


def _file_arrays():
    """arm2d's motion as numpy arrays, read by numpy (not by wmido)."""
    a = np.loadtxt(MOTION, delimiter=",", comments="#", skiprows=2)
    with open(MOTION) as f:
        labels = [l for l in f if not l.startswith("#")][0].strip().split(",")
    return {name: a[:, k] for k, name in enumerate(labels)}


def test_array_and_dataframe_motion_equal_the_file(tmp_path):
    kw = dict(model=ARM2D, method="wmido", plots=False, quiet=True)
    wmido.solve(motion=MOTION, **kw).write(tmp_path / "file")
    arrays = _file_arrays()
    wmido.solve(motion=arrays, motion_name=str(MOTION), **kw).write(tmp_path / "arrays")
    df = pd.read_csv(MOTION, comment="#")
    wmido.solve(motion=df, motion_name=str(MOTION), **kw).write(tmp_path / "df")
    # time as the index
    wmido.solve(motion=df.set_index("time"), motion_name=str(MOTION), **kw).write(tmp_path / "index")
    # a structured array, as numpy.genfromtxt(names=True) reads the file
    rec = np.genfromtxt(MOTION, delimiter=",", names=True, skip_header=1)
    assert rec.dtype.names == ("time", "shoulder_elevation", "elbow_flexion")
    wmido.solve(motion=rec, motion_name=str(MOTION), **kw).write(tmp_path / "rec")
    for other in ("arrays", "df", "index", "rec"):
        assert_same_folders(tmp_path / "file", tmp_path / other)
    # the text an array motion is read from gives back the arrays' bits
    text = wmido.motion_text(arrays)
    back = np.loadtxt(text.splitlines()[2:], delimiter=",")
    assert np.array_equal(back[:, 0], arrays["time"])
    assert np.array_equal(back[:, 2], arrays["elbow_flexion"])
    # degrees: the same motion in degrees gives the radians' run
    deg = {k: (v if k == "time" else np.degrees(v)) for k, v in arrays.items()}
    r = wmido.solve(motion=deg, in_degrees=True, **kw)
    assert r.summary["frames"] == 301
    assert abs(r.summary["total_cost"] / wmido.solve(motion=MOTION, **kw).summary["total_cost"] - 1) < 1e-9


def test_bad_motion_names_file_and_line(tmp_path):
    lines = MOTION.read_text().splitlines()
    lines[7] = lines[7].rsplit(",", 1)[0] + ",abc"
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(wmido.WmidoError) as e:
        wmido.solve(ARM2D, bad, out=tmp_path / "out", quiet=True)
    assert str(e.value).startswith(f"{bad}:8: elbow_flexion: "), str(e.value)
    assert "abc" in str(e.value)
    assert not (tmp_path / "out").exists()
    # in memory: the name given and the line of the row (row i: line i + 3)
    arrays = _file_arrays()
    arrays["time"][10] = arrays["time"][9]
    with pytest.raises(wmido.WmidoError, match=r"^trial-7:13: time: "):
        wmido.solve(ARM2D, arrays, motion_name="trial-7", quiet=True)
    with pytest.raises(wmido.WmidoError, match=r"column `elbow_flexion`: 3 values for 301 times"):
        wmido.solve(ARM2D, {**arrays, "elbow_flexion": [0.0, 1.0, 2.0]}, quiet=True)
    # a WmidoError is an Exception carrying the CLI's message
    assert issubclass(wmido.WmidoError, Exception)


def test_bad_options_are_errors():
    with pytest.raises(wmido.WmidoError, match="need 1 <= step <= window"):
        wmido.solve(ARM2D, window=4, step=5)
    with pytest.raises(wmido.WmidoError, match="invalid value 'fast' for method"):
        wmido.solve(ARM2D, method="fast")
    with pytest.raises(wmido.WmidoError, match="invalid value 'tape' for store"):
        wmido.solve(ARM2D, method="eid", store="tape")
    with pytest.raises(wmido.WmidoError, match="no such model file or folder"):
        wmido.solve("no/such/model")
    with pytest.warns(UserWarning, match="window ignored: method so does not use it"):
        wmido.solve(ARM2D, method="so", window=3, plots=False)
    with pytest.warns(UserWarning, match="store ignored: method mso does not use it"):
        wmido.solve(ARM2D, method="mso", store="memory", plots=False)


def test_verify_and_compare(tmp_path):
    v = wmido.verify(repeats=1)
    assert v["agree"] and len(v["rows"]) == 6
    assert [r["frames"] for r in v["rows"]] == [1, 4, 4, 10, 10, 20]
    m = wmido.verify(ARM2D)
    assert m["agree"] and m["windows"] == 60 and m["unsolved"] == 0
    c = wmido.compare(ARM2D, out=tmp_path)
    assert c["fig4_reference"] == "EID" and len(c["fig4"]) == 10
    assert (tmp_path / "fig4.csv").is_file() and (tmp_path / "fig7.png").is_file()
