"""The arm: its description files and the Pinocchio model that maps a camera twist to
joint velocities."""
