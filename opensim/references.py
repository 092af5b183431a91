#!/usr/bin/env python3
"""Reference values computed by OpenSim itself (issue #16).

Reads the models under ../shared/opensim/ (see its SOURCES.md; the data stay
there), generates its own motions -- deterministic sweeps of every free,
unlocked, independent coordinate over its range, one coordinate at a time
with the others at their defaults, then a few combined poses -- and writes,
per model, under host/tests/opensim_ref/<model>/:

  coordinates.csv  frame, then every coordinate's value (rad or m) at it;
                   a coupled coordinate takes its CoordinateCouplerConstraint's
                   value, a locked one its default
  bodies.csv       frame, body, origin in ground (px py pz, m), rotation
                   body-to-ground (r00 r01 r02 r10 ... r22, x_g = R x_b + p)
  muscles.csv      frame, muscle, muscle-tendon length (getLength, m),
                   moment arm about every coordinate (computeMomentArm, m),
                   wrapping included: arm26, thoracoscapular and
                   gait10dof18musc at every frame; rajagopal lengths only,
                   at every frame
  moment_arms.csv  rajagopal: frame, muscle, coordinate, moment arm
                   (computeMomentArm, m), OpenSim's non-zero ones only
                   (|r| > 1e-12 m): about every coordinate at frame 0 and
                   the combined poses, about the swept coordinate (and the
                   coordinates it couples) at each sweep frame

Every file starts with '#' lines naming the OpenSim version, the model file's
sha256 and the generating command; numbers have 17 significant digits. For
the larger models bodies.csv lists, at a sweep frame, only the bodies whose
pose differs from frame 0 (the default pose, where every body is listed, as
at the combined poses): that keeps the files small.

Usage (in a virtual environment with opensim/requirements.txt installed):
  python3 opensim/references.py            write the references
  python3 opensim/references.py --check    recompute into a temporary folder
                                           and exit 1 naming the first
                                           difference (values 1e-12 relative,
                                           what OpenSim's optimizers computed
                                           to their accuracy: OPTIMIZED;
                                           headers exactly)
Environment: WMIDO_OPENSIM_DATA, the data folder (default ../shared/opensim
beside the checkout).
"""

import fnmatch
import hashlib
import importlib
import os
import sys
import tempfile

import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
OUT = os.path.join(REPO, "host", "tests", "opensim_ref")
DATA = os.environ.get("WMIDO_OPENSIM_DATA", os.path.join(REPO, "..", "shared", "opensim"))
COMMAND = "python3 opensim/references.py"

# (name, model file under DATA, samples per coordinate sweep, muscles, sparse bodies?)
# muscles: "every frame" (lengths and moment arms at every frame), "lengths
# every frame" (lengths only, at every frame: Rajagopal's 80 muscles' moment
# arms about its 39 coordinates would be several MB), "poses
# with moment arms" / "poses" (at frame 0 and the combined poses only, with
# or without moment arms), None
MODELS = [
    ("arm26", "arm26/arm26.osim", 21, "every frame", False),
    ("thoracoscapular", "thoracoscapular/ThoracoscapularShoulderModel.osim", 5, "every frame", True),
    ("gait10dof18musc", "gait10dof18musc/subject01.osim", 5, "every frame", True),
    ("rajagopal", "rajagopal/Rajagopal2016.osim", 3, "lengths every frame", True),
]
# combined poses: every swept coordinate at this fraction of its range,
# alternating with 1 - fraction from one coordinate to the next
COMBINED = [0.25, 0.5, 0.8, 0.1]
# Further references, each computed by a module of its own beside this one,
# imported by main(): the module's FOLDER (under host/tests/opensim_ref) and
# compute(out_dir) -> the file names written there. Each module may import
# this one (`import references as R`) for header(), fmt(), sha256(), DATA,
# sto_rows() and the arm26 tools.
EXTRA = [
    "ref_muscle_analysis",
    "ref_functions",
    "ref_body_kinematics",
    "ref_joints",
    "ref_inverse_dynamics",
    "ref_wrap_methods",
    "ref_millard",
    "ref_degroote",
    "ref_coupled_moment_arms",
    "ref_so_bounds",
    "ref_thoracoscapular_motions",
    "ref_millard_equilibrium",
    "ref_so_gait",
    "ref_so_thoracoscapular",
    "ref_expression_force",
    "ref_passive_forces",
]
REL = 1e-12
ABS = 1e-15  # floor for values that are zero up to rounding
# What an optimizer inside OpenSim computed is reproducible only to that
# optimizer's accuracy from one machine to the next: its iterates follow
# the linear-algebra kernels of the CPU (the references were made on an
# Intel Xeon; rerun on an AMD EPYC, every deterministic file agreed to
# 1e-12, and these moved as their entry says). They are checked the way
# the results of such an optimizer are compared: (folder, file pattern,
# check, why), the check ("value", rel, abs) per value, ("rms", limit) per
# column over the rows, or ("shape",) labels and row count only. A file
# takes the first entry it matches; the headers (OpenSim's version, the
# model's sha256, the command) stay exact, and every other file is checked
# to REL and ABS per value.
OPTIMIZED = [
    ("thoracoscapular_motions", "*.csv", ("value", 1e-6, 1e-8),
     "assembled by OpenSim's Assembler: moved by 2.8e-8 relative, 9e-10 absolute"),
    ("so_thoracoscapular", "*_coordinates_*.csv", ("shape",),
     "IPOPT stops at its iteration limit at every frame (OpenSim's SO fails there), and where it "
     "stops depends on the machine's arithmetic: activations moved by up to 0.30"),
    ("*", "*activation.csv", ("rms", 0.025),
     "IPOPT (convergence 1e-4): values moved by up to 8.5e-3, column RMS by up to 2e-3; "
     "OpenSim's own SO test tolerance"),
    ("*", "*force.csv", ("rms", 4.0),
     "IPOPT's forces (N, N m): values moved by up to 20 N (tib_ant_l), column RMS by up to 3.3 N; "
     "OpenSim's own SO test tolerance"),
    ("so_thoracoscapular", "*_gh_reaction.csv", ("rms", 4.0),
     "JointReaction of IPOPT's forces, N: values moved by up to 0.64"),
    ("so_thoracoscapular", "*_violation.csv", ("rms", 1e-3),
     "IPOPT's constraint violations at its solution: values moved by up to 2.7e-5"),
]


def fmt(x):
    return "%.17g" % x


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def header(rel_model, digest):
    return [
        "# OpenSim %s (pip opensim), computed by OpenSim itself" % osim.GetVersion(),
        "# model ../shared/opensim/%s sha256 %s" % (rel_model, digest),
        "# generated by: %s" % COMMAND,
    ]


def sto_rows(path, every=1):
    """The labels and every `every`-th data row of a .sto file OpenSim
    wrote, comma-separated, the numbers with 17 significant digits."""
    with open(path) as f:
        lines = f.read().splitlines()
    start = lines.index("endheader") + 1
    out = [",".join(lines[start].split())]
    data = [line for line in lines[start + 1:] if line.strip()]
    for line in data[::every]:
        out.append(",".join(fmt(float(v)) for v in line.split()))
    return out


def arm26_inverse_dynamics(model_file, work, name):
    """OpenSim's InverseDynamicsTool on `model_file` along arm26's motion
    (0-1 s, 6 Hz as arm26_Setup_InverseDynamics.xml, Muscles excluded),
    writing `name` into `work`: its path."""
    tool = osim.InverseDynamicsTool()
    model = osim.Model(model_file)  # kept alive while the tool runs
    tool.setModel(model)
    tool.setCoordinatesFileName(os.path.join(DATA, "arm26", "arm26_InverseKinematics.mot"))
    tool.setLowpassCutoffFrequency(6.0)
    tool.setStartTime(0.0)
    tool.setEndTime(1.0)
    exclude = osim.ArrayStr()
    exclude.append("Muscles")
    tool.setExcludedForces(exclude)
    tool.setResultsDir(work)
    tool.setOutputGenForceFileName(name)
    # the tool writes with OpenSim's process-wide precision, which an
    # AnalyzeTool's setOutputPrecision changes: set here, so that the file
    # is the same whichever references ran before
    osim.IO.SetPrecision(17)
    assert tool.run()
    return os.path.join(work, name)


def arm26_static_optimization(model_file, work):
    """OpenSim's AnalyzeTool with arm26_Setup_StaticOptimization.xml's
    StaticOptimization on `model_file` along arm26's motion, results into
    `work`: the activation and force storages."""
    setup = osim.AnalyzeTool(os.path.join(DATA, "arm26", "arm26_Setup_StaticOptimization.xml"), False)
    setup.setModelFilename(model_file)
    setup.setCoordinatesFileName(os.path.join(DATA, "arm26", "arm26_InverseKinematics.mot"))
    setup.setResultsDir(work)
    setup.setOutputPrecision(17)
    setup_file = os.path.join(work, "setup.xml")
    setup.printToXML(setup_file)
    tool = osim.AnalyzeTool(setup_file)
    tool.run()
    return [os.path.join(work, "arm26_StaticOptimization_%s.sto" % k) for k in ["activation", "force"]]


def couplers(model):
    out = []
    cs = model.getConstraintSet()
    for i in range(cs.getSize()):
        c = osim.CoordinateCouplerConstraint.safeDownCast(cs.get(i))
        if c is None or not c.get_isEnforced():
            continue
        names = c.getIndependentCoordinateNames()
        indep = [names.get(k) for k in range(names.getSize())]
        out.append((c.getDependentCoordinateName(), indep, c.getFunction()))
    return out


def frames_of(model, state, samples):
    """The sweep and combined frames: a list of {coordinate: value}."""
    cs = model.getCoordinateSet()
    coords = [cs.get(i) for i in range(cs.getSize())]
    dependent = {d for d, _, _ in couplers(model)}
    default = {c.getName(): c.getDefaultValue() for c in coords}
    free = [
        c for c in coords
        if not c.get_locked() and c.getName() not in dependent and c.getRangeMax() > c.getRangeMin()
    ]
    frames = [dict(default)]
    for c in free:
        lo, hi = c.getRangeMin(), c.getRangeMax()
        for k in range(samples):
            f = dict(default)
            f[c.getName()] = lo + (hi - lo) * k / (samples - 1)
            frames.append(f)
    for frac in COMBINED:
        f = dict(default)
        for j, c in enumerate(free):
            w = frac if j % 2 == 0 else 1.0 - frac
            f[c.getName()] = c.getRangeMin() + (c.getRangeMax() - c.getRangeMin()) * w
        frames.append(f)
    return frames


def set_pose(model, state, frame, couple):
    cs = model.getCoordinateSet()
    for name, v in frame.items():
        cs.get(name).setValue(state, v, False)
    for dep, indep, fn in couple:
        x = osim.Vector(len(indep), 0.0)
        for k, n in enumerate(indep):
            x.set(k, cs.get(n).getValue(state))
        cs.get(dep).setValue(state, fn.calcValue(x), False)
    model.realizePosition(state)


def compute(name, rel_model, samples, muscles, sparse, out_dir):
    path = os.path.join(DATA, rel_model)
    digest = sha256(path)
    model = osim.Model(path)
    state = model.initSystem()
    couple = couplers(model)
    cs = model.getCoordinateSet()
    cnames = [cs.get(i).getName() for i in range(cs.getSize())]
    bodies = [model.getBodySet().get(i) for i in range(model.getBodySet().getSize())]
    mus = [model.getMuscles().get(i) for i in range(model.getMuscles().getSize())]
    frames = frames_of(model, state, samples)
    n_sweep = len(frames) - len(COMBINED)
    head = header(rel_model, digest)
    coord_rows, body_rows, muscle_rows, arm_rows = [], [], [], []
    base = None
    default = frames[0]
    dependents = {}
    for dep, indep, _ in couple:
        for n in indep:
            dependents.setdefault(n, []).append(dep)
    for i, f in enumerate(frames):
        set_pose(model, state, f, couple)
        coord_rows.append([str(i)] + [fmt(cs.get(n).getValue(state)) for n in cnames])
        poses = []
        for b in bodies:
            t = b.getTransformInGround(state)
            p, r = t.p(), t.R()
            poses.append([p.get(k) for k in range(3)] + [r.get(a, c) for a in range(3) for c in range(3)])
        if i == 0:
            base = poses
        for b, pose in zip(bodies, poses):
            if sparse and 0 < i < n_sweep and pose == base[bodies.index(b)]:
                continue
            body_rows.append([str(i), b.getName()] + [fmt(x) for x in pose])
        every = muscles in ("every frame", "lengths every frame")
        with_ma = muscles in ("every frame", "poses with moment arms")
        if muscles == "lengths every frame":
            # sparse moment arms: about every coordinate at frame 0 and the
            # combined poses, about the swept coordinate (and the ones it
            # couples) at a sweep frame; only OpenSim's non-zero values
            if i == 0 or i >= n_sweep:
                about = cnames
            else:
                swept = [n for n in f if f[n] != default[n]]
                about = swept + [d for n in swept for d in dependents.get(n, [])]
            for m in mus:
                for n in about:
                    v = m.computeMomentArm(state, cs.get(n))
                    if abs(v) > 1e-12:
                        arm_rows.append([str(i), m.getName(), n, fmt(v)])
        if every or (muscles and (i == 0 or i >= n_sweep)):
            for m in mus:
                row = [str(i), m.getName(), fmt(m.getLength(state))]
                if with_ma:
                    row += [fmt(m.computeMomentArm(state, cs.get(n))) for n in cnames]
                muscle_rows.append(row)
    os.makedirs(out_dir, exist_ok=True)
    files = {
        "coordinates.csv": (["frame"] + cnames, coord_rows),
        "bodies.csv": (
            ["frame", "body", "px", "py", "pz"] + ["r%d%d" % (a, c) for a in range(3) for c in range(3)],
            body_rows,
        ),
    }
    if muscles:
        mas = ["ma_" + n for n in cnames] if muscles in ("every frame", "poses with moment arms") else []
        files["muscles.csv"] = (["frame", "muscle", "length"] + mas, muscle_rows)
    if arm_rows:
        files["moment_arms.csv"] = (["frame", "muscle", "coordinate", "moment_arm"], arm_rows)
    for fname, (cols, rows) in files.items():
        with open(os.path.join(out_dir, fname), "w") as fh:
            fh.write("\n".join(head + [",".join(cols)] + [",".join(r) for r in rows]) + "\n")
    return sorted(files)


def same(a, b, rel=REL, tiny=ABS):
    """Whether two values are equal to `rel` relative plus `tiny`, NaN to
    NaN; text exactly."""
    try:
        x, y = float(a), float(b)
    except ValueError:
        return a == b
    if x != x or y != y:
        return x != x and y != y
    return abs(x - y) <= rel * max(abs(x), abs(y)) + tiny


def tolerance(folder, fname):
    """How a reference file's values are checked (see OPTIMIZED)."""
    for f, pattern, check, _why in OPTIMIZED:
        if fnmatch.fnmatch(folder, f) and fnmatch.fnmatch(fname, pattern):
            return check
    return ("value", REL, ABS)


def compare(committed, fresh, check=("value", REL, ABS)):
    """None, or the first difference in words (values as `check` says:
    see OPTIMIZED)."""
    if not os.path.isfile(committed):
        return "%s: missing (run %s)" % (committed, COMMAND)
    with open(committed) as f:
        a = f.read().splitlines()
    with open(fresh) as f:
        b = f.read().splitlines()
    if len(a) != len(b):
        return "%s: %d lines, computed %d" % (committed, len(a), len(b))
    squares, rows = {}, 0
    for n, (la, lb) in enumerate(zip(a, b), start=1):
        if la.startswith("#") or lb.startswith("#") or n == 4:
            if la != lb and " sha256 " in la + lb:
                return "%s:%d: the model file changed since the references were computed:\n  committed %s\n  now       %s" % (
                    committed, n, la, lb)
            if la != lb:
                return "%s:%d: header differs:\n  committed %s\n  computed  %s" % (committed, n, la, lb)
            continue
        ca, cb = la.split(","), lb.split(",")
        if len(ca) != len(cb):
            return "%s:%d: %d values, computed %d" % (committed, n, len(ca), len(cb))
        numbers = True
        for k, (x, y) in enumerate(zip(ca, cb)):
            try:
                fx, fy = float(x), float(y)
            except ValueError:
                numbers = False
                if x != y:
                    return "%s:%d: column %d: committed %s, computed %s" % (committed, n, k + 1, x, y)
                continue
            if check[0] == "value" and not same(x, y, check[1], check[2]):
                return "%s:%d: column %d: committed %s, computed %s" % (committed, n, k + 1, x, y)
            if check[0] == "rms" and k > 0:
                squares[k] = squares.get(k, 0.0) + (fx - fy) ** 2
        rows += numbers
    if check[0] == "rms" and rows:
        for k, sq in sorted(squares.items()):
            rms = (sq / rows) ** 0.5
            if not rms <= check[1]:
                return "%s: column %d: RMS difference %.3g over %d rows (limit %g)" % (
                    committed, k + 1, rms, rows, check[1])
    return None


def main(argv):
    osim.Logger.setLevelString("error")
    check = "--check" in argv[1:]
    if any(a != "--check" for a in argv[1:]):
        print(__doc__)
        return 2
    tmp = tempfile.mkdtemp(prefix="wmido-opensim-ref-") if check else None
    failures = []
    jobs = [(name, lambda out, m=m: compute(*m, out)) for m in MODELS for name in [m[0]]]
    for module in EXTRA:
        m = importlib.import_module(module)
        jobs.append((m.FOLDER, m.compute))
    for name, job in jobs:
        out = os.path.join(tmp, name) if check else os.path.join(OUT, name)
        files = job(out)
        for fname in files:
            if check:
                d = compare(os.path.join(OUT, name, fname), os.path.join(out, fname), tolerance(name, fname))
                if d:
                    failures.append(d)
                    print("FAIL " + d)
                else:
                    print("ok   %s/%s" % (name, fname))
            else:
                print("wrote %s" % os.path.relpath(os.path.join(out, fname), REPO))
    if failures:
        print("%d reference file(s) differ from OpenSim's values; if the change is intended, run %s"
              % (len(failures), COMMAND))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
