"""Metrics: roughness, lip regions, aggregation, ground-truth errors, agreement (docs/metrics.md)."""
