"""Geometry as small functions over arrays."""
