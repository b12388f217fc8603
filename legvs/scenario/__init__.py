"""Scenario files: the schema, the validated :class:`Scenario` and its camera."""
