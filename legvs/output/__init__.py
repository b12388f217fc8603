"""What people look at: plots, videos, the viewer and the markdown reports."""
