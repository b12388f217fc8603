"""Simulation backends: a free-flying camera (kinematic) and a MuJoCo eye-in-hand arm."""
