"""faceinspect: inspect facial animation by control-point interpolation."""

__version__ = "0.1.0"
