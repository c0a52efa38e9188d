"""The Textual inspector (SPEC §8). Only this package imports textual."""
