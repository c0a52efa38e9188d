"""Command line (docs/commands.md)."""
