"""OpenSim's Ligament, PointToPointSpring and BushingForce on arm26: their
forces, inverse dynamics and static optimization.

arm26 with PASSIVE (ours: the numbers are our choices, to exercise each
part of the force laws over arm26's motion) at the end of its ForceSet:

  elbow_posterior   a Ligament from the distal humerus to the olecranon,
                    wrapping over arm26's TRI cylinder, resting length
                    0.05 m, pcsa_force 150 N, OpenSim's default
                    force-length curve (a SimmSpline): slack with the
                    elbow straight, taut from about 25 deg of flexion
  cross_arm         a Ligament of three points (base, humerus, forearm)
                    across both joints with its own force_length_curve (a
                    PiecewiseLinearFunction), resting length 0.3 m,
                    pcsa_force 80 N: taut with the elbow straight, slack
                    beyond about 80 deg
  forearm_spring    a PointToPointSpring from the humerus to the forearm,
                    400 N/m, rest length 0.26 m: pulling with the elbow
                    straight, pushing beyond about 60 deg
  elbow_bushing     a BushingForce between an offset frame on the humerus
                    and one on the forearm near the elbow's centre, both
                    rotated (body-fixed X-Y-Z), every rotational and
                    translational stiffness and damping nonzero and
                    different: it resists the elbow's flexion and its
                    speed

Writes, under host/tests/opensim_ref/passive_forces/:

  arm26_passive_forces.xml
      PASSIVE, the objects the tests insert into arm26's ForceSet.
  samples.csv
      force, r_shoulder_elev (rad), r_elbow_flex (rad), their speeds
      (rad/s), then the force's path length (m: Ligament getLength; the
      spring's point distance from findStationLocationInGround; the
      bushing's none, "nan"), tension (N: Ligament getTension; "nan" for
      the others) and its generalized forces on r_shoulder_elev and
      r_elbow_flex (N m): the difference of OpenSim's
      InverseDynamicsSolver residuals at that state with zero
      accelerations and gravity off, every other force disabled, without
      and with the force (speeds zero but for the bushing's samples).
  id.csv
      OpenSim's InverseDynamicsTool on the model (arm26_InverseKinematics.mot,
      0-1 s, 6 Hz as arm26_Setup_InverseDynamics.xml, Muscles excluded):
      time (s), then each coordinate's generalized force (N m).
  so_activation.csv, so_force.csv
      OpenSim's AnalyzeTool with the StaticOptimization analysis of
      ../shared/opensim/arm26/arm26_Setup_StaticOptimization.xml on the
      model: time (s), then each muscle's activation and force (N), and
      the ligaments' and spring's forces as its force storage reports them.
"""

import math
import os
import tempfile

import opensim as osim

import references as R

FOLDER = "passive_forces"
REL = "arm26/arm26.osim"
SETUP = "arm26/arm26_Setup_StaticOptimization.xml"
PASSIVE = """        <Ligament name="elbow_posterior">
          <GeometryPath name="path">
            <PathPointSet>
              <objects>
                <PathPoint name="elbow_posterior-P1">
                  <socket_parent_frame>/bodyset/r_humerus</socket_parent_frame>
                  <location>-0.02 -0.24 -0.012</location>
                </PathPoint>
                <PathPoint name="elbow_posterior-P2">
                  <socket_parent_frame>/bodyset/r_ulna_radius_hand</socket_parent_frame>
                  <location>-0.0219 0.0105 -0.0008</location>
                </PathPoint>
              </objects>
            </PathPointSet>
            <PathWrapSet>
              <objects>
                <PathWrap name="elbow_posterior-wrap">
                  <wrap_object>TRI</wrap_object>
                  <method>hybrid</method>
                  <range>-1 -1</range>
                </PathWrap>
              </objects>
            </PathWrapSet>
          </GeometryPath>
          <resting_length>0.05</resting_length>
          <pcsa_force>150</pcsa_force>
        </Ligament>
        <Ligament name="cross_arm">
          <GeometryPath name="path">
            <PathPointSet>
              <objects>
                <PathPoint name="cross_arm-P1">
                  <socket_parent_frame>/bodyset/base</socket_parent_frame>
                  <location>-0.05 -0.02 0.14</location>
                </PathPoint>
                <PathPoint name="cross_arm-P2">
                  <socket_parent_frame>/bodyset/r_humerus</socket_parent_frame>
                  <location>0.02 -0.2 0.0</location>
                </PathPoint>
                <PathPoint name="cross_arm-P3">
                  <socket_parent_frame>/bodyset/r_ulna_radius_hand</socket_parent_frame>
                  <location>0.01 -0.05 0.02</location>
                </PathPoint>
              </objects>
            </PathPointSet>
          </GeometryPath>
          <resting_length>0.3</resting_length>
          <pcsa_force>80</pcsa_force>
          <force_length_curve>
            <PiecewiseLinearFunction>
              <x>0 1 1.05 1.2 2</x>
              <y>0 0 0.2 1 1.5</y>
            </PiecewiseLinearFunction>
          </force_length_curve>
        </Ligament>
        <PointToPointSpring name="forearm_spring">
          <socket_body1>/bodyset/r_humerus</socket_body1>
          <socket_body2>/bodyset/r_ulna_radius_hand</socket_body2>
          <point1>0.01 -0.1 0.03</point1>
          <point2>0.01 -0.12 0.02</point2>
          <stiffness>400</stiffness>
          <rest_length>0.26</rest_length>
        </PointToPointSpring>
        <BushingForce name="elbow_bushing">
          <socket_frame1>humerus_bushing</socket_frame1>
          <socket_frame2>forearm_bushing</socket_frame2>
          <frames>
            <PhysicalOffsetFrame name="humerus_bushing">
              <socket_parent>/bodyset/r_humerus</socket_parent>
              <translation>0.0061 -0.2904 -0.0123</translation>
              <orientation>0.1 0.2 -0.3</orientation>
            </PhysicalOffsetFrame>
            <PhysicalOffsetFrame name="forearm_bushing">
              <socket_parent>/bodyset/r_ulna_radius_hand</socket_parent>
              <translation>0.002 0.004 -0.001</translation>
              <orientation>-0.2 0.15 0.25</orientation>
            </PhysicalOffsetFrame>
          </frames>
          <rotational_stiffness>0.8 1.2 0.6</rotational_stiffness>
          <translational_stiffness>2000 3000 2500</translational_stiffness>
          <rotational_damping>0.3 0.2 0.1</rotational_damping>
          <translational_damping>20 30 25</translational_damping>
        </BushingForce>
"""
ELBOW_DEG = [0, 10, 20, 25, 30, 40, 50, 60, 70, 80, 90, 110, 130]
SHOULDER = [-0.4, 0.0, 0.7]
FORCES = ["elbow_posterior", "cross_arm", "forearm_spring", "elbow_bushing"]
# the bushing's speeds (rad/s) at every pose; the others are sampled at rest
BUSHING_SPEEDS = [(0.0, 0.0), (0.4, -1.5), (-0.3, 2.0)]
COORDINATES = ["r_shoulder_elev", "r_elbow_flex"]


def with_passive(text):
    """arm26's text with PASSIVE at the end of its ForceSet."""
    k = text.rindex("</objects>", 0, text.index("</ForceSet>"))
    return text[:k] + PASSIVE + text[k:]


def samples(model_file):
    """Each force's length, tension and generalized forces at the states."""
    model = osim.Model(model_file)
    model.setGravity(osim.Vec3(0))
    state = model.initSystem()
    fs = model.getForceSet()
    solver = osim.InverseDynamicsSolver(model)
    zero = osim.Vector(state.getNU(), 0.0)
    cs = model.getCoordinateSet()
    index = {}  # each coordinate's index in the state's u
    for c in COORDINATES:
        for other in COORDINATES:
            cs.get(other).setSpeedValue(state, 1.0 if other == c else 0.0)
        u = state.getU()
        index[c] = next(k for k in range(state.getNU()) if u.get(k) == 1.0)

    def residual(applied):
        for i in range(fs.getSize()):
            fs.get(i).setAppliesForce(state, fs.get(i).getName() == applied)
        tau = solver.solve(state, zero)
        return [tau.get(index[c]) for c in COORDINATES]

    out = ["force,r_shoulder_elev,r_elbow_flex,r_shoulder_elev_speed,r_elbow_flex_speed,length,tension,"
           + ",".join(COORDINATES)]
    for name in FORCES:
        speeds = BUSHING_SPEEDS if name == "elbow_bushing" else [(0.0, 0.0)]
        for sh in SHOULDER:
            for el in ELBOW_DEG:
                for u in speeds:
                    cs.get("r_shoulder_elev").setValue(state, sh, False)
                    cs.get("r_elbow_flex").setValue(state, math.radians(el), False)
                    for c, v in zip(COORDINATES, u):
                        cs.get(c).setSpeedValue(state, v)
                    model.realizeVelocity(state)
                    force = fs.get(name)
                    lig = osim.Ligament.safeDownCast(force)
                    spring = osim.PointToPointSpring.safeDownCast(force)
                    length = tension = float("nan")
                    if lig is not None:
                        length, tension = lig.getLength(state), lig.getTension(state)
                    elif spring is not None:
                        p1 = spring.getBody1().findStationLocationInGround(state, spring.getPoint1())
                        p2 = spring.getBody2().findStationLocationInGround(state, spring.getPoint2())
                        length = math.sqrt(sum((p1.get(k) - p2.get(k)) ** 2 for k in range(3)))
                    off, on = residual(None), residual(name)
                    q = [a - b for a, b in zip(off, on)]
                    out.append(",".join([name, R.fmt(sh), R.fmt(math.radians(el)), R.fmt(u[0]), R.fmt(u[1]),
                                         R.fmt(length), R.fmt(tension)] + [R.fmt(x) for x in q]))
    return out


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(R.DATA, REL)
    head = R.header(REL, R.sha256(path))
    note = "# arm26 with ref_passive_forces.PASSIVE (arm26_passive_forces.xml) at the end of its ForceSet"
    files = []
    work = tempfile.mkdtemp(prefix="wmido-passive-forces-")
    cwd = os.getcwd()
    os.chdir(work)  # OpenSim writes its log into the working folder
    try:
        with open(os.path.join(out_dir, "arm26_passive_forces.xml"), "w") as f:
            f.write(PASSIVE)
        files.append("arm26_passive_forces.xml")
        with open(path) as f:
            text = f.read()
        model_file = os.path.join(work, "arm26_passive_forces.osim")
        with open(model_file, "w") as f:
            f.write(with_passive(text))
        tables = [
            ("samples.csv", ["# each force alone, gravity off: length, tension, the InverseDynamicsSolver residual without it minus with it"],
             samples(model_file)),
            ("id.csv", ["# InverseDynamicsTool, arm26_InverseKinematics.mot, 0-1 s, 6 Hz, Muscles excluded"],
             R.sto_rows(R.arm26_inverse_dynamics(model_file, work, 'passive_forces_id.sto'))),
        ]
        act, force = R.arm26_static_optimization(model_file, work)
        for kind, storage in [("activation", act), ("force", force)]:
            tables.append(("so_%s.csv" % kind, ["# AnalyzeTool + StaticOptimization of ../shared/opensim/%s" % SETUP],
                           R.sto_rows(storage)))
        for name, extra, body in tables:
            with open(os.path.join(out_dir, name), "w") as f:
                f.write("\n".join(head + [note] + extra + body) + "\n")
            files.append(name)
    finally:
        os.chdir(cwd)
    return files
