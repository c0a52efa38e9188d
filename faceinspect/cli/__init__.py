"""Command line (SPEC §10)."""
