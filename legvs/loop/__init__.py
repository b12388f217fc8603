"""The closed loop: one servo step, the single-run loop, the batched free-flying loop,
the record (:class:`Trajectory`) and how a run's end is named."""
