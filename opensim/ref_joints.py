"""Every OpenSim joint kind, checked by OpenSim itself (issue #16).

Builds a test model of our own (written beside the references, as
joints.osim): one chain from the ground through a FreeJoint, BallJoint,
GimbalJoint, UniversalJoint, SliderJoint, PlanarJoint, PinJoint, two
CustomJoints (one with a constant rotation1 -- Simbody's velocity quirk 1 --
and Constant, LinearFunction, PolynomialFunction and SimmSpline axes; one
with a coordinate driving all three rotations and a translation -- quirk 2;
MultiplierFunction is in the shared models, and building one here crashes
the Python bindings), a ScapulothoracicJoint with a non-zero winging axis,
a WeldJoint and a PinJoint after it; every joint frame has its own
translation and orientation, every body products of inertia. At a few random states (q, u, u_dot uniform)
it writes under host/tests/opensim_ref/joints/:

  joints.osim       the model
  coordinates.csv   state, then q_<c>, u_<c>, udot_<c> of every coordinate
  bodies.csv        state, body, origin (px py pz, m), rotation (r00 ... r22,
                    body to ground), angular velocity (wx wy wz), origin
                    velocity (vx vy vz), angular acceleration (alx aly alz),
                    origin acceleration (ax ay az), all in ground

Run through references.py (EXTRA); it writes and checks these files.
"""

import hashlib
import os
import random

import opensim as osim

STATES = 5
SEED = 16


def _v(*x):
    return osim.Vec3(*x)


def _poly(*c):
    """A PolynomialFunction, coefficients highest power first."""
    v = osim.Vector(len(c), 0.0)
    for i, x in enumerate(c):
        v.set(i, x)
    return osim.PolynomialFunction(v)


def build():
    m = osim.Model()
    m.setName("joints")
    m.setGravity(_v(0, -9.80665, 0))
    rng = random.Random(SEED)

    def frame():
        return (_v(*[rng.uniform(-0.1, 0.1) for _ in range(3)]),
                _v(*[rng.uniform(-1.0, 1.0) for _ in range(3)]))

    bodies = []
    for i in range(12):
        b = osim.Body("b%d" % i, 1.0 + 0.1 * i, _v(0.01 * i, -0.02, 0.005),
                      osim.Inertia(0.1, 0.12, 0.08, 0.001, -0.002, 0.003))
        m.addBody(b)
        bodies.append(b)

    def place(kind, name, parent, child, *extra):
        (lp, op), (lc, oc) = frame(), frame()
        j = kind(name, parent, lp, op, child, lc, oc, *extra)
        m.addJoint(j)
        return j

    place(osim.FreeJoint, "free", m.getGround(), bodies[0])
    place(osim.BallJoint, "ball", bodies[0], bodies[1])
    place(osim.GimbalJoint, "gimbal", bodies[1], bodies[2])
    place(osim.UniversalJoint, "universal", bodies[2], bodies[3])
    place(osim.SliderJoint, "slider", bodies[3], bodies[4])
    place(osim.PlanarJoint, "planar", bodies[4], bodies[5])
    place(osim.PinJoint, "pin", bodies[5], bodies[6])

    def custom(name, parent, child, axes):
        st = osim.SpatialTransform()
        for k, (axis, coords, fn) in enumerate(axes):
            ta = st.updTransformAxis(k)
            ta.setAxis(_v(*axis))
            names = osim.ArrayStr()
            for c in coords:
                names.append(c)
            ta.setCoordinateNames(names)
            ta.set_function(fn)
        return place(osim.CustomJoint, name, parent, child, st)

    spline = osim.SimmSpline()
    for x, y in [(-2.0, -0.01), (-1.0, 0.02), (0.0, 0.0), (0.5, 0.03), (1.5, -0.02), (2.5, 0.01)]:
        spline.addPoint(x, y)
    custom("custom_a", bodies[6], bodies[7], [
        ((1, 0, 0), [], osim.Constant(0.4)),
        ((0.3, 1, 0.2), ["ca_1"], _poly(0.2, -0.5, 1.1, 0.05)),
        ((0, 0.1, 1), ["ca_2"], osim.LinearFunction(2.0, 0.1)),
        ((1, 0, 0), ["ca_1"], spline),
        ((0, 1, 0), [], osim.Constant(0.05)),
        ((0, 0, 1), ["ca_2"], osim.LinearFunction(0.7, -0.02)),
    ])
    custom("custom_b", bodies[7], bodies[8], [
        ((0, 0, 1), ["cb"], osim.LinearFunction(1.0, 0.0)),
        ((1, 0, 0), ["cb"], osim.LinearFunction(-0.5, 0.1)),
        ((0, 1, 0), ["cb"], _poly(0.3, -0.2, 0.1)),
        ((1, 0, 0), ["cb"], _poly(0.01, 0.02)),
        ((0, 1, 0), [], osim.Constant(0.0)),
        ((0, 0, 1), [], osim.Constant(0.0)),
    ])
    (lp, op), (lc, oc) = frame(), frame()
    st = osim.ScapulothoracicJoint("scapulothoracic", bodies[8], lp, op, bodies[9], lc, oc,
                                   _v(0.08, 0.2, 0.09), osim.Vec2(0.02, -0.015), 0.4)
    m.addJoint(st)
    place(osim.WeldJoint, "weld", bodies[9], bodies[10])
    place(osim.PinJoint, "pin_end", bodies[10], bodies[11])
    m.finalizeConnections()
    return m


def compute(out_dir):
    # imported here: references.py imports this module at its top
    import references as ref

    os.makedirs(out_dir, exist_ok=True)
    osim_path = os.path.join(out_dir, "joints.osim")
    build().printToXML(osim_path)
    with open(osim_path, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    model = osim.Model(osim_path)
    state = model.initSystem()
    matter = model.getMatterSubsystem()
    cs = model.getCoordinateSet()
    cnames = [cs.get(i).getName() for i in range(cs.getSize())]
    uidx = {}
    for n in cnames:
        for i in range(cs.getSize()):
            cs.get(i).setSpeedValue(state, 0.0)
        cs.get(n).setSpeedValue(state, 1.0)
        u = state.getU()
        hits = [k for k in range(u.size()) if u.get(k) != 0.0]
        assert len(hits) == 1, (n, hits)
        uidx[n] = hits[0]
    bodies = [model.getBodySet().get(i) for i in range(model.getBodySet().getSize())]
    rng = random.Random(SEED + 1)
    coord_rows, body_rows = [], []
    for k in range(STATES):
        q = {n: rng.uniform(-1.2, 1.2) for n in cnames}
        u = {n: rng.uniform(-2.0, 2.0) for n in cnames}
        ud = {n: rng.uniform(-5.0, 5.0) for n in cnames}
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
            row += [ref.fmt(cs.get(n).getValue(state)), ref.fmt(cs.get(n).getSpeedValue(state)),
                    ref.fmt(ud[n])]
        coord_rows.append(row)
        for b in bodies:
            t = b.getTransformInGround(state)
            v = b.getVelocityInGround(state)
            a = acc.get(int(b.getMobilizedBodyIndex()))
            vals = [t.p().get(i) for i in range(3)] + [t.R().get(r, c) for r in range(3) for c in range(3)]
            vals += [v.get(0).get(i) for i in range(3)] + [v.get(1).get(i) for i in range(3)]
            vals += [a.get(0).get(i) for i in range(3)] + [a.get(1).get(i) for i in range(3)]
            body_rows.append([str(k), b.getName()] + [ref.fmt(x) for x in vals])
    head = ref.header("x", digest)
    head[1] = "# model host/tests/opensim_ref/joints/joints.osim (built by opensim/ref_joints.py) sha256 %s" % digest
    cols = ["state"] + ["%s_%s" % (p, n) for n in cnames for p in ("q", "u", "udot")]
    bcols = (["state", "body", "px", "py", "pz"] + ["r%d%d" % (a, c) for a in range(3) for c in range(3)]
             + ["wx", "wy", "wz", "vx", "vy", "vz", "alx", "aly", "alz", "ax", "ay", "az"])
    for fname, (c, rows) in {"coordinates.csv": (cols, coord_rows), "bodies.csv": (bcols, body_rows)}.items():
        with open(os.path.join(out_dir, fname), "w") as fh:
            fh.write("\n".join(head + [",".join(c)] + [",".join(r) for r in rows]) + "\n")
    return ["bodies.csv", "coordinates.csv", "joints.osim"]
