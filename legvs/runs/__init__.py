"""Experiments built from scenarios: preflight checks, single runs, sweeps, basin maps
and their executors."""
