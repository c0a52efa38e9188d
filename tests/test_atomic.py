"""Reading and writing text (faceinspect/io/atomic.py): a UTF-8 byte-order mark is accepted, and the
temporaries of runs that died are removed."""

from __future__ import annotations

import subprocess
import sys

from faceinspect.io.label_files import read_labels
from faceinspect.io.perceptual import read_perceptual, read_syllable_roughness
from faceinspect.io.setup import read_setup
from faceinspect.io.wfm import read_wfm
from faceinspect.reports.exports import export_run

BOM = "\ufeff"


def test_a_utf8_bom_is_accepted(tmp_path, candide_path):
    setup = tmp_path / "s.txt"
    setup.write_text(BOM + "name=t\nalpha=2\n", encoding="utf-8")
    assert read_setup(setup).profiles[0].name == "t"
    wfm = tmp_path / "c.wfm"
    wfm.write_text(BOM + candide_path.read_text(), encoding="utf-8")
    assert len(read_wfm(wfm).vertices) == 113
    labels = tmp_path / "l.txt"
    labels.write_text(BOM + "0\t0.5\tpa\n", encoding="utf-8")
    assert read_labels(labels)[0].text == "pa"
    perceptual = tmp_path / "p.csv"
    perceptual.write_text(BOM + "syllable,animation_recognition_pct,real_video_recognition_pct\npa,50,60\n", encoding="utf-8")
    assert read_perceptual(perceptual).syllables == ("pa",)
    rough = tmp_path / "r.csv"
    rough.write_text(BOM + "syllable,mean_roughness\npa,0.5\n", encoding="utf-8")
    assert read_syllable_roughness(rough) == (["pa"], [0.5])


def test_stale_temporaries_of_dead_runs_are_removed(tmp_path, default_result):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    stale = tmp_path / f".out.fi-tmp-{pid}-abc"
    stale.mkdir()
    (stale / "dataMetrics.txt").write_text("half")
    stale_file = tmp_path / f".r.fi-tmp-{pid}-xyz.txt"
    stale_file.write_text("half")
    export_run(default_result, tmp_path / "out")
    from faceinspect.io.atomic import write_text_atomic

    write_text_atomic(tmp_path / "r.txt", "whole\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "r.txt"]
