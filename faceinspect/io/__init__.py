"""Readers and writers of every input and output format (SPEC §3)."""
