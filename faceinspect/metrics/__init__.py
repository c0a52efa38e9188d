"""Metrics: roughness, lip regions, aggregation, ground-truth errors, agreement (SPEC §6)."""
