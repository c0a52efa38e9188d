"""Perceptual and roughness tables (faceinspect/io/perceptual.py)."""

from __future__ import annotations

from helpers import raises_naming

from faceinspect.cli.main import main
from faceinspect.io.perceptual import read_syllable_roughness


def test_a_short_row_in_a_roughness_table_is_an_input_error(tmp_path):
    rough = tmp_path / "r.csv"
    rough.write_text("syllable,mean_roughness\npa,0.1\npi\n")
    assert raises_naming(rough, read_syllable_roughness, rough).line == 3
    rough.write_text("mean_roughness,syllable\n0.1,pa\n0.2\n")
    assert raises_naming(rough, read_syllable_roughness, rough).line == 3
    assert main(["agreement", "--roughness", str(rough)]) == 2
