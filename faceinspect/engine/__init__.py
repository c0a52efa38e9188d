"""The pipeline: load → register → project → bind → deform → measure (docs/architecture.md#pipeline)."""
