"""Command line (README, "What it does")."""
