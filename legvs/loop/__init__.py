"""The closed loop: one servo step, the single-run loop, the batched free-flying loop,
the record (:class:`~legvs.loop.trajectory.Trajectory`) and how a run's end is named."""
