"""Frames -> image measurements: segmentation of dark ink, sub-pixel centroids and the
grey-level (dense) moments of a frame."""
