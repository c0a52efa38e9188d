"""Perceptual and roughness tables (faceinspect/io/perceptual.py)."""

from __future__ import annotations

import pytest
from helpers import raises_naming

from faceinspect import paths
from faceinspect.cli.main import main
from faceinspect.errors import InputError
from faceinspect.io.perceptual import read_perceptual, read_syllable_roughness
from faceinspect.io.syllables import THESIS_SYLLABLES


def test_a_short_row_in_a_roughness_table_is_an_input_error(tmp_path):
    rough = tmp_path / "r.csv"
    rough.write_text("syllable,mean_roughness\npa,0.1\npi\n")
    assert raises_naming(rough, read_syllable_roughness, rough).line == 3
    rough.write_text("mean_roughness,syllable\n0.1,pa\n0.2\n")
    assert raises_naming(rough, read_syllable_roughness, rough).line == 3
    assert main(["agreement", "--roughness", str(rough)]) == 2


def test_perceptual_table_is_the_thesis_appendix_c(tmp_path):
    table = read_perceptual(paths.PERCEPTUAL_TABLE)
    assert sorted(table.syllables) == sorted(THESIS_SYLLABLES)
    assert table.lookup("pa") == (66.67, 91.67)
    bad = tmp_path / "p.csv"
    bad.write_text("syllable,animation_recognition_pct,real_video_recognition_pct\npa,150,1\n")
    with pytest.raises(InputError) as info:
        read_perceptual(bad)
    assert info.value.line == 2
