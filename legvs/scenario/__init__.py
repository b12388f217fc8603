"""Scenario files: the schema, the validated :class:`~legvs.scenario.spec.Scenario` and its
camera."""
