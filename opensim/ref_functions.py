"""OpenSim's functions of one variable, evaluated by OpenSim itself.

Every case is an OpenSim function element (XML), read by OpenSim's own
deserializer (OpenSimObject.makeObjectFromFile, so the old tags
NaturalCubicSpline and natCubicSpline go through OpenSim's alias to
SimmSpline) and evaluated with calcValue and calcDerivative of orders 1 and 2.
The cases are (a) synthetic ones of every kind: SimmSpline and
PiecewiseLinearFunction with 2, 3, 4 and 7 uneven knots and one with a gap
below 1e-7, GCVSpline of half order 1 to 4 (degree 1, 3, 5, 7; error
variance 0), Constant, LinearFunction, PolynomialFunction, nested
MultiplierFunction; (b) every distinct function element of the four models
under ../shared/opensim/ (found by a small XML walk here, outermost elements
only). Points: every knot, the midpoints (every 9th of both for the long
GCV recordings), 1e-13 inside and 5e-13 inside each
end knot, and outside on both sides (for functions without knots, a fixed
set of points). Writes, under host/tests/opensim_ref/functions/:

  definitions.toml  [[case]] name, source (synthetic or model:owner), kind,
                    f = the function in wmido's TOML form (numbers as
                    OpenSim parsed them, shortest round-trip repr)
  functions.csv     case, x, value, d1, d2
"""

import math
import os
import tempfile
import xml.etree.ElementTree as ET

import opensim as osim

MODELS = [
    ("arm26", "arm26/arm26.osim"),
    ("thoracoscapular", "thoracoscapular/ThoracoscapularShoulderModel.osim"),
    ("gait10dof18musc", "gait10dof18musc/subject01.osim"),
    ("rajagopal", "rajagopal/Rajagopal2016.osim"),
]
KINDS = {
    "Constant", "LinearFunction", "PolynomialFunction", "MultiplierFunction",
    "SimmSpline", "NaturalCubicSpline", "natCubicSpline", "PiecewiseLinearFunction", "GCVSpline",
}
SPLINES = {"SimmSpline", "NaturalCubicSpline", "natCubicSpline", "PiecewiseLinearFunction", "GCVSpline"}
NO_KNOTS = [-2.0, -0.5, 0.0, 0.3, 1.0, 2.5]

UNEVEN = [-0.7, -0.25, 0.1, 0.95, 1.2, 2.0, 2.35, 3.1, 3.3, 4.0, 4.9]
VALUES = [0.3, -0.4, 1.1, 0.8, -0.2, 0.65, 1.5, 1.45, -0.9, 0.05, 0.7]


def knots_xml(tag, x, y, extra=""):
    return "<%s name=\"f\">%s<x>%s</x><y>%s</y></%s>" % (
        tag, extra, " ".join(repr(v) for v in x), " ".join(repr(v) for v in y), tag)


def gcv(m):
    return "<half_order>%d</half_order><error_variance>0</error_variance>" % m


def synthetic():
    """(name, xml) of the synthetic cases."""
    out = []
    for tag, short in [("SimmSpline", "simm"), ("PiecewiseLinearFunction", "pwl")]:
        for n in [2, 3, 4, 7]:
            out.append(("%s_%d" % (short, n), knots_xml(tag, UNEVEN[:n], VALUES[:n])))
        gap = [0.0, 0.5, 0.5 + 5e-8, 1.2, 2.0]
        out.append(("%s_gap" % short, knots_xml(tag, gap, [0.1, 0.4, 0.41, -0.3, 0.2])))
    out.append(("natural_tag", knots_xml("NaturalCubicSpline", UNEVEN[:5], VALUES[:5])))
    out.append(("nat_tag", knots_xml("natCubicSpline", UNEVEN[:6], VALUES[1:7])))
    for m in [1, 2, 3, 4]:
        for n in sorted({2 * m, 2 * m + 3, 11}):
            out.append(("gcv%d_%d" % (2 * m - 1, n), knots_xml("GCVSpline", UNEVEN[:n], VALUES[:n], gcv(m))))
    # as the tools use it: quintic on a long uniform recording (600 Hz, a
    # force-plate-like signal), on jittered samples, and the other degrees
    # with gaps from 0.1 to 0.8 of their mean
    ts = [i / 600.0 for i in range(240)]
    signal = [800.0 * math.sin(math.pi * min(t, 0.3) / 0.3) ** 2 + 30.0 * math.sin(40.0 * t) for t in ts]
    out.append(("gcv5_uniform_240", knots_xml("GCVSpline", ts, signal, gcv(3))))
    jit = [t + 0.0004 * math.sin(7.0 * i) for i, t in enumerate(ts)]
    out.append(("gcv5_jittered_240", knots_xml("GCVSpline", jit, signal, gcv(3))))
    wide = [-1.0, -0.4, 0.3, 0.45, 1.2, 2.0, 2.1, 3.0, 3.7, 3.8, 4.6, 5.5]
    for m in [1, 2, 3, 4]:
        out.append(("gcv%d_wide" % (2 * m - 1), knots_xml("GCVSpline", wide, VALUES + [0.4], gcv(m))))
    out.append(("constant", "<Constant name=\"f\"><value>0.25</value></Constant>"))
    out.append(("linear", "<LinearFunction name=\"f\"><coefficients>-1.5 0.2</coefficients></LinearFunction>"))
    out.append(("polynomial", "<PolynomialFunction name=\"f\"><coefficients>0.5 -1 0 2 0.3</coefficients></PolynomialFunction>"))
    out.append(("multiplier_simm", "<MultiplierFunction name=\"f\"><function>%s</function><scale>-0.7</scale></MultiplierFunction>"
                % knots_xml("SimmSpline", UNEVEN[:7], VALUES[:7])))
    out.append(("multiplier_nested", "<MultiplierFunction name=\"f\"><function><MultiplierFunction><function>"
                "<PolynomialFunction><coefficients>1 -2 0.5</coefficients></PolynomialFunction>"
                "</function><scale>3</scale></MultiplierFunction></function><scale>0.5</scale></MultiplierFunction>"))
    return out


def numbers(e, tag, default):
    c = e.find(tag)
    if c is None or c.text is None:
        return default
    return [float(t) for t in c.text.split()]


def inner(e):
    fe = e.find("function")
    return [c for c in fe if c.tag in KINDS][0]


def toml(e):
    """The element `e` in wmido's TOML form, and the x at which to evaluate."""
    t = e.tag
    if t == "Constant":
        return "{ constant = %r }" % numbers(e, "value", [0.0])[0], None
    if t == "LinearFunction":
        return "{ linear = [%r, %r] }" % tuple(numbers(e, "coefficients", [1.0, 0.0])), None
    if t == "PolynomialFunction":
        return "{ polynomial = [%s] }" % ", ".join(repr(v) for v in numbers(e, "coefficients", [1.0])), None
    if t == "MultiplierFunction":
        f, x = toml(inner(e))
        return "{ multiplier = { scale = %r, function = %s } }" % (numbers(e, "scale", [1.0])[0], f), x
    x, y = numbers(e, "x", []), numbers(e, "y", [])
    data = "x = [%s], y = [%s]" % (", ".join(repr(v) for v in x), ", ".join(repr(v) for v in y))
    if t == "PiecewiseLinearFunction":
        return "{ piecewise_linear = { %s } }" % data, x
    if t == "GCVSpline":
        m = int(numbers(e, "half_order", [0])[0])
        if numbers(e, "error_variance", [0.0])[0] != 0.0:
            raise ValueError("GCVSpline with error_variance != 0 in a reference case")
        return "{ gcv_spline = { degree = %d, %s } }" % (2 * m - 1, data), x
    return "{ simm_spline = { %s } }" % data, x


def points(x):
    if x is None:
        return NO_KNOTS
    lo, hi = x[0], x[-1]
    span = hi - lo
    mids = [(a + b) / 2 for a, b in zip(x, x[1:])]
    if len(x) > 20:  # long recordings: every 9th knot and midpoint
        x, mids = x[::9] + [hi], mids[4::9]
    ends = [lo + 1e-13, lo + 5e-13, hi - 1e-13, hi - 5e-13]
    outside = [lo - 0.25 * span, lo - 1e-9, hi + 1e-9, hi + 0.25 * span]
    return sorted(set(x + mids + ends + outside))


def model_cases(data):
    # each model's distinct function elements, named model_1, model_2, ...
    """(name, source, xml) of every distinct outermost function element."""
    out, seen = [], set()
    for model, rel in MODELS:
        root = ET.parse(os.path.join(data, rel)).getroot()
        count = [0]

        def walk(e, owner):
            name = e.get("name")
            here = "%s/%s" % (owner, name) if name and e.tag not in KINDS else owner
            if e.tag in KINDS:
                key = ET.tostring(e, encoding="unicode").strip()
                key = key.replace(' name="%s"' % name, "") if name else key
                if key not in seen:
                    seen.add(key)
                    count[0] += 1
                    out.append(("%s_%d" % (model, count[0]), "%s:%s" % (model, here), key))
                return
            for c in e:
                walk(c, here if c.tag not in ("objects",) else here)

        walk(root, "")
    return out


def compute(out_dir):
    import references as refs  # here, not at the top: references imports this module

    os.makedirs(out_dir, exist_ok=True)
    data = refs.DATA
    lines = []
    for model, rel in MODELS:
        h = refs.header(rel, refs.sha256(os.path.join(data, rel)))
        lines = h if not lines else lines[:-1] + [h[1], lines[-1]]
    cases = [(n, "synthetic", x) for n, x in synthetic()] + model_cases(data)
    tmp = tempfile.mkdtemp(prefix="wmido-functions-")
    path = os.path.join(tmp, "f.xml")
    defs = list(lines) + [""]
    rows = list(lines) + ["case,x,value,d1,d2"]
    d1, d2 = osim.StdVectorInt([0]), osim.StdVectorInt([0, 0])
    for name, source, xml in cases:
        with open(path, "w") as f:
            f.write("<OpenSimDocument Version=\"40000\">%s</OpenSimDocument>" % xml)
        obj = osim.OpenSimObject.makeObjectFromFile(path)
        fn = osim.Function.safeDownCast(obj)
        e = ET.fromstring(xml)
        spec, knots = toml(e)
        defs += ["[[case]]", "name = %r" % name, "source = %r" % source,
                 "kind = %r" % obj.getConcreteClassName(), "f = %s" % spec, ""]
        for t in points(knots):
            v = osim.Vector(1, t)
            rows.append(",".join([name, refs.fmt(t), refs.fmt(fn.calcValue(v)),
                                  refs.fmt(fn.calcDerivative(d1, v)), refs.fmt(fn.calcDerivative(d2, v))]))
    os.remove(path)
    os.rmdir(tmp)
    with open(os.path.join(out_dir, "definitions.toml"), "w") as f:
        f.write("\n".join(defs))
    with open(os.path.join(out_dir, "functions.csv"), "w") as f:
        f.write("\n".join(rows) + "\n")
    return ["definitions.toml", "functions.csv"]
