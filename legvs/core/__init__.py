"""Numerical foundations shared by every stage: compiled kernels, first-order jets,
linear algebra, rigid-body geometry, and bounded reading of user files."""
