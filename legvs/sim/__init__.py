"""Simulation backends behind one contract (:mod:`legvs.sim.base`).

* :mod:`legvs.sim.kinematic`: a free-flying camera (exact projection, no rendering);
* :mod:`legvs.sim.arm` + :mod:`legvs.sim.mujoco` + :mod:`legvs.sim.scene`: the MuJoCo
  eye-in-hand arm (rendered frames, Pinocchio joint control).

Importing this package loads no simulator. Off-screen rendering needs ``MUJOCO_GL`` set
before MuJoCo is first imported; the command line sets it (:func:`legvs.sim.gl.use_gl`).
"""
