"""The true plant's MuJoCo model, compiled from the same URDF as the nominal model
(``mujoco.MjSpec``) and given the scenario's true parameters:

* link masses / inertias scaled by the scenario's fixed draw, the true payload as an extra body;
* one fixed tendon per motor whose coefficients are a row of G (gear ratio times the wrist
  coupling matrix), so the tendon length *is* the motor angle; the rotor + gearbox inertia is
  that tendon's ``armature`` (exact reflected inertia G^T J G, coupling included);
* one actuator per motor tendon with ``filterexact`` dynamics: the current loop's first-order
  lag, simulated exactly at the physics rate, saturated at the peak motor torque;
* joint Coulomb friction as MuJoCo ``frictionloss`` (a constraint, so stiction is exact),
  viscous friction as joint damping (the kernel adds the Stribeck rise and the load term);
* optionally (scenario ``elasticity``) elastic gears: a motor-side coordinate per joint on a
  massless body, the gearbox as a spring-damper tendon between it and the link joint; the
  encoders then measure the motors, not the links. The gear tendon's ``frictionloss`` is the
  gearbox hysteresis (scenario ``hysteresis``): spring plus friction on the deflection give the
  torque-deflection loop of a real reducer.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ffgym.config import ControllerConfig, RobotSpec, TrueParams
from ffgym.config.urdf import without_geometry
from ffgym.provenance import check_stack


def build_mjmodel(
    robot: RobotSpec, tp: TrueParams, cfg: ControllerConfig
) -> tuple[mujoco.MjModel, int]:
    """Compile the true plant. Returns the model and the body id of the TCP frame."""
    check_stack()  # once per process: another engine or stack moves the plant's numbers
    spec = mujoco.MjSpec.from_string(without_geometry(robot.urdf))
    spec.compiler.fusestatic = False  # keep the TCP frame and payload as bodies
    spec.option.timestep = cfg.physics_dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    if any(robot.mount):  # the robot stands at ``mount`` in the cell (world) frame
        for b in spec.worldbody.bodies:
            b.pos = np.asarray(b.pos) + np.asarray(robot.mount, float)
    names = _true_links(spec, tp)
    bodies = {b.name: b for b in spec.bodies}
    tcp = bodies.get(robot.tcp_frame)
    if tcp is None:
        raise ValueError(f"TCP frame {robot.tcp_frame!r} not found among MuJoCo bodies")
    if tp.payload.mass > 0:
        pl = tcp.parent.add_body(name="payload")
        pl.mass = tp.payload.mass
        pl.ipos = np.asarray(tp.payload.com, float)
        pl.inertia = np.asarray(tp.payload.inertia, float)
        pl.explicitinertial = True
    motor_side = _elastic_gears(spec, tp, names) if tp.stiffness is not None else names
    _drives(spec, robot, tp, cfg, motor_side)
    model = spec.compile()
    return model, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.tcp_frame)


def _true_links(spec: mujoco.MjSpec, tp: TrueParams) -> list[str]:
    """Give the links their true mass, inertia and joint friction; returns the joint names."""
    joints = [j for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE]
    for i, j in enumerate(joints):
        body = j.parent  # the link this joint moves: scale mass and inertia together
        body.mass = body.mass * tp.link_scale[i]
        body.inertia = np.asarray(body.inertia) * tp.link_scale[i]
        j.frictionloss = tp.coulomb[i]
        damping = np.zeros(3)
        damping[0] = tp.viscous[i]
        j.damping = damping
    return [j.name for j in joints]


def _elastic_gears(spec: mujoco.MjSpec, tp: TrueParams, names: list[str]) -> list[str]:
    """Elastic gears (Spong's reduced model): a motor-side coordinate per joint, phi (rad,
    joint units, = q for rigid gears), on a massless world-fixed body; the gearbox is a
    spring-damper tendon phi_i - q_i; the rotors drive phi, the links feel the springs.
    Returns the motor-side joint names."""
    assert tp.stiffness is not None and tp.stiffness_damping is not None  # set together
    motor_side = []
    for i, jn in enumerate(names):
        rotor = spec.worldbody.add_body(name=f"rotor{i + 1}")
        rotor.mass, rotor.inertia, rotor.explicitinertial = 1e-6, [1e-9] * 3, True
        jr = rotor.add_joint(name=f"{jn}_motor", type=mujoco.mjtJoint.mjJNT_HINGE)
        jr.armature = 1e-6
        motor_side.append(jr.name)
        gear = spec.add_tendon(name=f"gear{i + 1}")
        gear.wrap_joint(jr.name, 1.0)
        gear.wrap_joint(jn, -1.0)
        gear.stiffness = np.array([tp.stiffness[i], 0.0, 0.0])  # linear term only
        gear.damping = np.array([tp.stiffness_damping[i], 0.0, 0.0])
        if tp.hysteresis is not None:  # friction on the deflection: the hysteresis loop
            gear.frictionloss = tp.hysteresis[i]
        gear.springlength = np.array([0.0, 0.0])
    return motor_side


def _drives(
    spec: mujoco.MjSpec,
    robot: RobotSpec,
    tp: TrueParams,
    cfg: ControllerConfig,
    motor_side: list[str],
) -> None:
    """One tendon per motor (a row of G over the motor-side joints, the rotor inertia as its
    armature) and one current-loop actuator on it, saturated at the peak motor torque."""
    G = robot.drives.motor_matrix()
    peak = robot.drives.peak_motor_torque()
    tau_c = 1.0 / (2 * np.pi * cfg.current_bandwidth_hz)
    for i in range(len(motor_side)):
        ten = spec.add_tendon(name=f"motor{i + 1}")
        for jn, c in zip(motor_side, G[i]):
            if c != 0.0:
                ten.wrap_joint(jn, float(c))
        ten.armature = tp.motor_inertia[i]
        act = spec.add_actuator(name=f"drive{i + 1}", target=f"motor{i + 1}")
        act.trntype = mujoco.mjtTrn.mjTRN_TENDON
        act.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
        dynprm = np.zeros(len(act.dynprm))
        dynprm[0] = tau_c
        act.dynprm = dynprm
        gainprm = np.zeros(len(act.gainprm))
        gainprm[0] = 1.0
        act.gainprm = gainprm
        act.ctrllimited = True
        act.ctrlrange = np.array([-peak[i], peak[i]])
