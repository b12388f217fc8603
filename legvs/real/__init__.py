"""A real camera: the servo object that turns frames into camera twists, and frame sources."""
