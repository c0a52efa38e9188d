"""Offscreen rendering (SPEC §9). Only this package imports pyrender / OpenGL."""
