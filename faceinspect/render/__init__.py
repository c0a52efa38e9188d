"""Offscreen rendering (docs/commands.md, "Snapshots and charts"). Only this package imports pyrender / OpenGL."""
