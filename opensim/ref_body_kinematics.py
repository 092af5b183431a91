"""Body velocities and accelerations computed by OpenSim itself (issue #16).

For each model of references.MODELS, a few random states: every unlocked
coordinate that no coupler sets at a uniform q in its range (a locked one at
its default), uniform speeds u in [-2, 2] and rates u_dot in [-5, 5] (a locked
coordinate's u and u_dot 0; a coupled coordinate's q, u, u_dot from its
coupler by the chain rule). u is OpenSim's speed (Coordinate.setSpeedValue),
u_dot goes through SimbodyMatterSubsystem.calcBodyAccelerationFromUDot.
Constraints are not enforced (setValue(..., False), no assembly): this is the
tree's kinematics at those states. Written under
host/tests/opensim_ref/body_kinematics/:

  <model>_coordinates.csv  state, then q_<c>, u_<c>, udot_<c> of every coordinate
  <model>_bodies.csv       state, body, angular velocity (wx wy wz, rad/s),
                           origin velocity (vx vy vz, m/s), angular
                           acceleration (alx aly alz, rad/s^2), origin
                           acceleration (ax ay az, m/s^2), all in ground

Run through references.py (EXTRA); it writes and checks these files.
"""

import os
import random

import opensim as osim

STATES = 4
SEED = 20261216


def _derivative(fn, x, order):
    comps = osim.StdVectorInt()
    for _ in range(order):
        comps.append(0)
    v = osim.Vector(1, x)
    return fn.calcDerivative(comps, v)


def _u_index(cs, state, name):
    """The index in the state's u of a coordinate's speed."""
    for i in range(cs.getSize()):
        cs.get(i).setSpeedValue(state, 0.0)
    cs.get(name).setSpeedValue(state, 1.0)
    u = state.getU()
    hits = [k for k in range(u.size()) if u.get(k) != 0.0]
    assert len(hits) == 1, (name, hits)
    return hits[0]


def compute_model(ref, name, rel_model, out_dir):
    path = os.path.join(ref.DATA, rel_model)
    digest = ref.sha256(path)
    model = osim.Model(path)
    state = model.initSystem()
    matter = model.getMatterSubsystem()
    cs = model.getCoordinateSet()
    cnames = [cs.get(i).getName() for i in range(cs.getSize())]
    uidx = {n: _u_index(cs, state, n) for n in cnames}
    couple = ref.couplers(model)
    dependent = {d for d, _, _ in couple}
    bodies = [model.getBodySet().get(i) for i in range(model.getBodySet().getSize())]
    rng = random.Random(SEED)
    coord_rows, body_rows = [], []
    for k in range(STATES):
        q, u, ud = {}, {}, {}
        for n in cnames:
            c = cs.get(n)
            if c.get_locked():
                q[n], u[n], ud[n] = c.getDefaultValue(), 0.0, 0.0
            elif n in dependent:
                continue
            else:
                q[n] = rng.uniform(c.getRangeMin(), c.getRangeMax())
                u[n] = rng.uniform(-2.0, 2.0)
                ud[n] = rng.uniform(-5.0, 5.0)
        for dep, indep, fn in couple:
            assert len(indep) == 1, (dep, indep)
            x = q[indep[0]]
            f1, f2 = _derivative(fn, x, 1), _derivative(fn, x, 2)
            q[dep] = fn.calcValue(osim.Vector(1, x))
            u[dep] = f1 * u[indep[0]]
            ud[dep] = f2 * u[indep[0]] ** 2 + f1 * ud[indep[0]]
        for n in cnames:
            cs.get(n).setValue(state, q[n], False)
        model.realizePosition(state)
        for n in cnames:
            cs.get(n).setSpeedValue(state, u[n])
        model.realizeVelocity(state)
        udot = osim.Vector(state.getNU(), 0.0)
        for n in cnames:
            udot.set(uidx[n], ud[n])
        acc = osim.VectorOfSpatialVec()
        matter.calcBodyAccelerationFromUDot(state, udot, acc)
        row = [str(k)]
        for n in cnames:
            # what OpenSim holds (a locked coordinate refuses setValue)
            row += [ref.fmt(cs.get(n).getValue(state)), ref.fmt(cs.get(n).getSpeedValue(state)),
                    ref.fmt(ud[n])]
        coord_rows.append(row)
        for b in bodies:
            v = b.getVelocityInGround(state)
            a = acc.get(int(b.getMobilizedBodyIndex()))
            vals = [v.get(0).get(i) for i in range(3)] + [v.get(1).get(i) for i in range(3)]
            vals += [a.get(0).get(i) for i in range(3)] + [a.get(1).get(i) for i in range(3)]
            body_rows.append([str(k), b.getName()] + [ref.fmt(x) for x in vals])
    os.makedirs(out_dir, exist_ok=True)
    head = ref.header(rel_model, digest)
    cols = ["state"] + ["%s_%s" % (p, n) for n in cnames for p in ("q", "u", "udot")]
    bcols = ["state", "body", "wx", "wy", "wz", "vx", "vy", "vz", "alx", "aly", "alz", "ax", "ay", "az"]
    files = {
        "%s_coordinates.csv" % name: (cols, coord_rows),
        "%s_bodies.csv" % name: (bcols, body_rows),
    }
    for fname, (c, rows) in files.items():
        with open(os.path.join(out_dir, fname), "w") as fh:
            fh.write("\n".join(head + [",".join(c)] + [",".join(r) for r in rows]) + "\n")
    return sorted(files)


def compute(out_dir):
    # imported here: references.py imports this module at its top
    import references as ref

    files = []
    for name, rel_model, *_ in ref.MODELS:
        files += compute_model(ref, name, rel_model, out_dir)
    return files
