"""The Textual inspector (docs/inspector.md). Only this package imports textual."""
