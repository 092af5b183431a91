"""OpenSim's ExpressionBasedCoordinateForce on arm26: its values, ID and SO.

arm26 with the three ExpressionBasedCoordinateForces of FORCES added to
its ForceSet (a polynomial in q on r_shoulder_elev; an exp/step limit
with qdot damping and a clamped trigonometric law on r_elbow_flex; every
expression in SI units: q in rad, qdot in rad/s, the force in N·m, as
OpenSim evaluates them, with no degree conversion). Writes, under
host/tests/opensim_ref/expression_force/:

  expression_forces.xml
      FORCES as an OpenSim ForceSet document: the forces the other files
      are computed with, read back by the tests.
  quirk_forces.xml
      QUIRKS, the same way: further ExpressionBasedCoordinateForces on
      r_elbow_flex, only sampled (below), whose expressions exercise
      Lepton's parsing as OpenSim uses it (its whitespace removal, number
      tokens such as `1e` and `1e400`, `-2^2`, right-associative `^`,
      subexpressions after `;`, every function, and the simplifications
      of ParsedExpression::optimize such as `q/q` = 1 at q = 0).
  samples.csv
      force, q (rad), u (rad/s), the force's generalized force (N·m) as
      OpenSim computes it (getRecordValues at a state realized to
      Velocity) at a grid of (q, u) per force: every force of FORCES on
      the model with FORCES (GRID), every force of QUIRKS on the model
      with QUIRKS (QUIRK_GRID, 0 among the q: `q/q` and `0/q` there).
  id.csv
      time (s), then every coordinate's generalized force (N·m) from
      OpenSim's InverseDynamicsTool on arm26 with FORCES along
      arm26_InverseKinematics.mot (muscles excluded, 6 Hz low-pass,
      0-1 s), every frame.
  so_activation.csv, so_force.csv
      time (s), then every muscle's activation (dimensionless) or force
      (N) at each frame of OpenSim's StaticOptimization (AnalyzeTool with
      ../shared/opensim/arm26/arm26_Setup_StaticOptimization.xml: its
      motion, 6 Hz, activation exponent 2, use_muscle_physiology true) on
      arm26 with FORCES; the force file also has FORCES' columns.
"""

import os
import tempfile

import opensim as osim

import references as R

FOLDER = "expression_force"
REL = "arm26/arm26.osim"
SETUP = "arm26/arm26_Setup_StaticOptimization.xml"
MOTION = "arm26/arm26_InverseKinematics.mot"
CUTOFF = 6.0
# (name, coordinate, expression)
FORCES = [
    ("shoulder_poly", "r_shoulder_elev", "-4*(q-0.25) + 1.5*q^2 - 0.6*q^3"),
    ("elbow_limit", "r_elbow_flex", "-0.5*step(q-1.1)*(exp(5*(q-1.1))-1) - 0.2*qdot"),
    ("elbow_trig", "r_elbow_flex", "max(-1.5, min(2, 2.5*sin(2*q) - 0.4*cos(q)*qdot + atan(qdot)/3))"),
]
QUIRKS = [
    ("q_1e", "1e*q + 2"),
    ("q_1e400", "1e400 + 1e-400 + 1e3.4"),
    ("q_blank", "2 3*q + 1 e2*qdot + 1.5 E-1"),
    ("q_neg_pow", "-2^2 + 2^3^2 - q^2 + 2*-q + 1--qdot"),
    ("q_self", "q/q + (q-q) + q*0 + 0^q + q^0 + 0/q"),
    ("q_powers", "abs(q)^0.5 + (q+1)^-2 + q^4 + (q+1)^-3 + abs(qdot)^2.5 + q^1 + (q+2)^-1 + (q+1)^0.3"),
    ("q_sub", "a*q + b; a = 2*c; b=3 ; c = qdot"),
    ("q_trig", "sin(q) + cos(qdot) + sec(q) + csc(q+2) + tan(q/2) + cot(q+1)"),
    ("q_arc", "asin(q/2) + acos(q/3) + atan(qdot) + sinh(q) + cosh(qdot) + tanh(q*qdot)"),
    ("q_special", "erf(q) + erfc(qdot) + step(q-0.5) + delta(qdot) + square(q) + cube(qdot) + recip(q+3)"),
    ("q_minmax", "min(q, qdot) - max(q, -qdot) + abs(q - qdot) + sqrt(abs(qdot)) + log(q + 2) + exp(-q)"),
    ("q_consts", "(2*q)*3/4 - 5/(q+2) + 7.5e-1*(qdot/2.5)/3 - (-q)*(-qdot) + 1/(1/q)"),
]
# (q in rad, u in rad/s) per coordinate: the ranges the motion covers and
# beyond, across the limit's onset and the trigonometric law's clamps
GRID = {
    "r_shoulder_elev": [(q, u) for q in [-1.0, -0.2, 0.0, 0.05, 0.7, 2.0] for u in [-2.0, 0.0, 1.5]],
    "r_elbow_flex": [(q, u) for q in [0.0, 0.3, 0.8, 1.1, 1.2, 1.5, 1.7, 2.2] for u in [-3.0, 0.0, 0.5, 2.5]],
}
# QUIRKS' (q, u), where every one of them is finite (the check compares numbers)
QUIRK_GRID = [(q, u) for q in [-0.6, 0.0, 0.3, 1.1, 1.9] for u in [-1.5, 0.0, 2.0]]


def force_set(forces, name):
    """`forces` as an OpenSim ForceSet document."""
    objects = "".join(
        """      <ExpressionBasedCoordinateForce name="%s">
        <coordinate>%s</coordinate>
        <expression>%s</expression>
      </ExpressionBasedCoordinateForce>
""" % f for f in forces)
    return """<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
  <ForceSet name="%s">
    <objects>
%s    </objects>
  </ForceSet>
</OpenSimDocument>
""" % (name, objects)


def model_with(forces, path):
    """arm26 with `forces` added, written to `path`."""
    model = osim.Model(os.path.join(R.DATA, REL))
    for name, coordinate, expression in forces:
        f = osim.ExpressionBasedCoordinateForce(coordinate, expression)
        f.setName(name)
        model.addForce(f)
    model.finalizeConnections()
    model.printToXML(path)
    return path


def samples(model_file, forces, grid=None):
    """`forces`' generalized forces at `grid` (default GRID of the coordinate)."""
    model = osim.Model(model_file)
    state = model.initSystem()
    out = []
    for name, coordinate, _ in forces:
        force = model.getForceSet().get(name)
        c = model.getCoordinateSet().get(coordinate)
        for q, u in grid or GRID[coordinate]:
            c.setValue(state, q, False)
            c.setSpeedValue(state, u)
            model.realizeVelocity(state)
            out.append(",".join([name, R.fmt(q), R.fmt(u), R.fmt(force.getRecordValues(state).get(0))]))
        c.setValue(state, 0.0, False)
        c.setSpeedValue(state, 0.0)
    return out


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    head = R.header(REL, R.sha256(os.path.join(R.DATA, REL)))
    note = "# arm26 with the ExpressionBasedCoordinateForces of expression_forces.xml"
    files = []
    work = tempfile.mkdtemp(prefix="wmido-expression-")
    cwd = os.getcwd()
    os.chdir(work)  # OpenSim writes its log into the working folder
    try:
        quirks = [(n, "r_elbow_flex", e) for n, e in QUIRKS]
        for name, forces in [("expression_forces.xml", FORCES), ("quirk_forces.xml", quirks)]:
            with open(os.path.join(out_dir, name), "w") as f:
                f.write(force_set(forces, name[:-4]))
            files.append(name)
        model_file = model_with(FORCES, os.path.join(work, "arm26_expression.osim"))
        quirk_file = model_with(quirks, os.path.join(work, "arm26_quirks.osim"))
        with open(os.path.join(out_dir, "samples.csv"), "w") as f:
            f.write("\n".join(head + ["# expression_forces.xml's and quirk_forces.xml's forces: getRecordValues at (q, u)",
                                      "force,q,u,generalized_force"]
                              + samples(model_file, FORCES)
                              + samples(quirk_file, quirks, QUIRK_GRID)) + "\n")
        files.append("samples.csv")
        with open(os.path.join(out_dir, "id.csv"), "w") as f:
            f.write("\n".join(head + [note + "; InverseDynamicsTool, %s, %g Hz, Muscles excluded" % (MOTION, CUTOFF)]
                              + R.sto_rows(R.arm26_inverse_dynamics(model_file, work, 'expression_id.sto'))) + "\n")
        files.append("id.csv")
        act, force = R.arm26_static_optimization(model_file, work)
        for kind, storage in [("activation", act), ("force", force)]:
            name = "so_%s.csv" % kind
            with open(os.path.join(out_dir, name), "w") as f:
                f.write("\n".join(head + [note + "; AnalyzeTool with ../shared/opensim/%s" % SETUP]
                                  + R.sto_rows(storage)) + "\n")
            files.append(name)
    finally:
        os.chdir(cwd)
    return files
