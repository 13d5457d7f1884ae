"""Right-arm control: mink differential IK at the control rate, joint impedance at the physics rate.

Two loops (rates in ``ControlConfig``; the defaults are a 100 Hz control tick over the scene's
physics step, e.g. 500 Hz):

* Control tick (``control_dt``): mink solves the differential IK of the right arm's seven joints
  toward the plan's TCP pose. The IK runs on a robot-only model
  (``assets/panda/panda.xml``: the arm, the hand and its two finger joints, nothing else), so
  the objects' free joints and the left arm are not part of the problem at all. Tasks: a ``FrameTask`` on the ``tcp`` site
  (position cost 1, orientation cost ``orientation_cost``) and a ``PostureTask`` toward the
  initial configuration with a small cost (it only resolves the arm's redundancy); limits:
  ``ConfigurationLimit`` and ``VelocityLimit`` (Franka's published joint speed limits times
  ``velocity_scale``); solver daqp. The IK velocity ``v`` is integrated into the desired
  configuration ``q_d <- q_d + v dt`` (open loop on ``q_d``: the IK never sees the measured
  state, so contacts do not feed back into the plan) and ``qd_d = v``. The QP is mink's (the
  tasks' ``compute_qp_objective`` plus Levenberg-Marquardt damping; both limits are boxes on
  ``dq``, handed to daqp as bounds, see ``ArmIK._solve``). A tick whose target equals the
  previous one and whose IK has converged (dwells, settling) is skipped: its solution is
  ``v = 0``. Between two ticks the impedance target moves linearly, ``q_d + v (t - t_k)``.
* Physics step: the joint impedance law ``tau = K (q_d - q) + D (qd_d - qd) + qfrc_bias``,
  clipped to the torque limits (87 N m joints 1-4, 12 N m joints 5-7), for the right arm towards
  ``(q_d, qd_d)`` and for the left arm towards its situation configuration with zero velocity.
  ``qfrc_bias`` (gravity + Coriolis) is the one of the current state: each step is
  ``mj_step1`` (kinematics, bias), the law, then ``mj_step2``.

Gains (``ControlConfig``), per joint 1..7: ``K = (600, 600, 600, 600, 250, 150, 50)`` N m/rad
(the stiffness of Franka's joint impedance example) and ``D = (50, 50, 50, 50, 20, 15, 8)``
N m s/rad, which is near critical damping for the Panda's joint-space inertia in its usual
poses; chosen by the tests in ``tests/test_control.py`` (hold and circle tracking).

IK reachability: the error between the plan's pose and the IK model's TCP at ``q_d`` is tracked;
if it stays above ``ik_position_tolerance`` (or ``ik_orientation_tolerance``) for longer than
``ik_grace_s`` the IK is declared unable to follow the plan (``ik_failed``), as it is when the
QP has no solution (``mink.NoSolutionFound``). The tolerances (5 cm, 0.5 rad) mark a plan the
arm cannot follow at all, not a tracking error: where a joint limit holds the hand a few
centimetres off the plan, the arm goes on as close as it can get, as the paper's
impedance-controlled arms do, and the physical outcome (grasp, collisions, placement) judges
the trial. The IK error is reported either way (``tracking_error['ik_max_m']``).

The pieces, one concept a module: ``envs.sim.control_config`` (``ControlConfig``, the Panda's
limits), ``envs.sim.arm_ik`` (``ArmIK``), ``envs.sim.impedance`` (``JointImpedance``,
``arms_impedance``), ``envs.sim.reach_monitor`` (``ReachMonitor``); this module is their public
API.
"""

from __future__ import annotations

from envs.sim.arm_ik import ArmIK
from envs.sim.control_config import PANDA_TORQUE_LIMITS, PANDA_VELOCITY_LIMITS, ControlConfig
from envs.sim.impedance import JointImpedance, arms_impedance
from envs.sim.reach_monitor import ReachMonitor

__all__ = [
    "PANDA_TORQUE_LIMITS",
    "PANDA_VELOCITY_LIMITS",
    "ArmIK",
    "ControlConfig",
    "JointImpedance",
    "ReachMonitor",
    "arms_impedance",
]
