"""The pipeline: load → register → project → bind → deform → measure (SPEC §4)."""
