"""Offscreen rendering (README, "Snapshots and charts"). Only this package imports pyrender / OpenGL."""
