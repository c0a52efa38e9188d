"""The Textual inspector (README, "What it does"). Only this package imports textual."""
