"""The simulated Franka Panda: the generic simulated arm (trajgen.robots.sim_arm) on the
Panda's world, under the name the rest of trajgen has long used for it."""

from __future__ import annotations

from trajgen.robots.sim_arm import IK_POS_TOL, IK_ROT_TOL, SimArm

__all__ = ["IK_POS_TOL", "IK_ROT_TOL", "SimPanda"]

SimPanda = SimArm
"""The simulated arm; on a World built for the Panda (the default) it is the Panda."""
