"""The servo law ``v_c = -lambda L^+ (s - s*)`` and the visibility guard that shapes its error."""
