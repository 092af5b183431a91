"""DeGrooteFregly2016Muscle's curves and rigid-tendon forces, by OpenSim itself.

No shared model uses the class, so gait10dof18musc's 18 Millard muscles are
converted by OpenSim's own DeGrooteFregly2016Muscle.replaceMuscles (F0,
optimal fibre length, tendon slack length, pennation, max contraction
velocity and the passive strain at one norm force, 0.7, carried over).
Writes, under host/tests/opensim_ref/degroote/:

  curves.csv  width_scale, e0, curve, x, value, d1: calcActiveForceLength-
              Multiplier(+Derivative) at active_force_width_scale 1, 1.25
              and 1.6, calcForceVelocityMultiplier (d1 blank: OpenSim has no
              derivative call for it) and calcPassiveForceMultiplier
              (+Derivative) at passive_fiber_strain_at_one_norm_force 0.6
              and 0.7, on a grid.
  forces.csv  muscle, pose, l_mt, v_mt, e0, so_active, rigid_active,
              rigid_passive: at the poses of ref_millard.py (the same
              coordinate values and speeds), so_active =
              calcInextensibleTendonActiveFiberForce(s, 1);
              rigid_active/rigid_passive = getActiveFiberForceAlongTendon and
              getPassiveFiberElasticForceAlongTendon at activation 1 with
              ignore_tendon_compliance set, realised to Dynamics.
"""

import os

import opensim as osim

import references as R
import ref_millard as M

FOLDER = "degroote"
REL = "gait10dof18musc/subject01.osim"


def converted(rigid):
    model = osim.Model(os.path.join(R.DATA, REL))
    model.initSystem()
    osim.DeGrooteFregly2016Muscle.replaceMuscles(model)
    ms = model.getMuscles()
    for i in range(ms.getSize()):
        osim.DeGrooteFregly2016Muscle.safeDownCast(ms.get(i)).set_ignore_tendon_compliance(rigid)
    return model, model.initSystem()


def compute(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    head = R.header(REL, R.sha256(os.path.join(R.DATA, REL)))
    curves = []
    for w in [1.0, 1.25, 1.6]:
        for e0 in [0.6, 0.7]:
            m = osim.DeGrooteFregly2016Muscle()
            m.set_active_force_width_scale(w)
            m.set_passive_fiber_strain_at_one_norm_force(e0)
            m.finalizeFromProperties()
            for k in range(41):
                x = 0.1 + 0.05 * k
                curves.append([R.fmt(w), R.fmt(e0), "active", R.fmt(x),
                               R.fmt(m.calcActiveForceLengthMultiplier(x)),
                               R.fmt(m.calcActiveForceLengthMultiplierDerivative(x))])
                curves.append([R.fmt(w), R.fmt(e0), "passive", R.fmt(x),
                               R.fmt(m.calcPassiveForceMultiplier(x)),
                               R.fmt(m.calcPassiveForceMultiplierDerivative(x))])
    for k in range(41):
        v = -1.2 + 0.06 * k
        curves.append(["1", "0.6", "velocity", R.fmt(v),
                       R.fmt(osim.DeGrooteFregly2016Muscle.calcForceVelocityMultiplier(v)), ""])
    model, state = converted(False)
    rigid, rstate = converted(True)
    forces = []
    for k in range(M.POSES):
        M.set_pose(model, state, k)
        M.set_pose(rigid, rstate, k)
        rms = rigid.getMuscles()
        for i in range(rms.getSize()):
            osim.DeGrooteFregly2016Muscle.safeDownCast(rms.get(i)).setActivation(rstate, 1.0)
        rigid.realizeDynamics(rstate)
        mus = model.getMuscles()
        for i in range(mus.getSize()):
            m = osim.DeGrooteFregly2016Muscle.safeDownCast(mus.get(i))
            r = osim.DeGrooteFregly2016Muscle.safeDownCast(rms.get(i))
            forces.append([m.getName(), str(k), R.fmt(m.getLength(state)), R.fmt(m.getLengtheningSpeed(state)),
                           R.fmt(m.get_passive_fiber_strain_at_one_norm_force()),
                           R.fmt(m.calcInextensibleTendonActiveFiberForce(state, 1.0)),
                           R.fmt(r.getActiveFiberForceAlongTendon(rstate)),
                           R.fmt(r.getPassiveFiberElasticForceAlongTendon(rstate))])
    M.write(out_dir, "curves.csv", head, ["width_scale", "e0", "curve", "x", "value", "d1"], curves)
    M.write(out_dir, "forces.csv", head,
            ["muscle", "pose", "l_mt", "v_mt", "e0", "so_active", "rigid_active", "rigid_passive"], forces)
    return ["curves.csv", "forces.csv"]
