"""Names say which variant: one function (``Variant.file_name``) names a variant in every file
name (exports, snapshots, downloads), every export records its variant in ``variant.json``,
and ``resultados.txt`` keeps a label with spaces one field (docs/formats.md, "Names")."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from PIL import Image
from PIL.PngImagePlugin import PngImageFile
from textual.widgets import Input
from tui_helpers import until

from faceinspect.cli.main import main
from faceinspect.engine.study import read_study
from faceinspect.engine.variant import Variant
from faceinspect.reports.exports import EXPORT_FILES, format_resultados
from faceinspect.tui.messages import FileWritten

REPO = Path(__file__).resolve().parent.parent


def test_every_study_variant_has_a_name_of_its_own():
    names = {s.letter: s.variant.file_name("default") for s in read_study()}
    assert len(set(names.values())) == len(names), names
    assert names["I"] != names["J"] != names["K"] != names["I"]  # planar bones at three radii


def test_the_name_holds_every_part_of_the_variant():
    assert Variant.create().file_name("default") == "default-barycentrics2"
    assert Variant.create("barycentrics2", "distance", "30").file_name("default") == "default-barycentrics2-distance-r30"
    v = Variant.create("planarbones", "planarbones", "50%", {"n": 3}, "mask")
    assert v.file_name("my head") == "my_head-planarbones-planarbones-r50pct-n=3.0-disc=mask"
    assert v.file_name() == "planarbones-planarbones-r50pct-n=3.0-disc=mask"
    assert Variant.create(discontinuity="none").file_name() == "barycentrics2-disc=none"
    assert Variant.create("barycentrics2", "distance", "30").file_name("a/b%c") == "a_b_c-barycentrics2-distance-r30"


def test_snapshots_of_study_variants_i_j_k_do_not_collide(tmp_path):
    from faceinspect.render.snapshot import snapshot_path

    class Result:
        scene_name = "default"

        def __init__(self, variant):
            self.variant = variant

    study = {s.letter: s.variant for s in read_study()}
    paths = {snapshot_path(Result(study[x]), 7, folder=tmp_path) for x in "IJK"}  # type: ignore[arg-type]
    assert len(paths) == 3 and all(p.name.endswith("-f0007.png") for p in paths)
    assert tmp_path / "default-planarbones-planarbones-r50pct-f0007.png" in paths


def test_an_export_records_its_variant_and_keeps_the_thesis_files_as_they_were(tmp_path, capsys):
    out = tmp_path / "e"
    assert main(["run", "--weights", "distance", "--radius", "30", "--param", "local=3", "--export", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(EXPORT_FILES)
    record = json.loads((out / "variant.json").read_text(encoding="utf-8"))
    variant = Variant.create("barycentrics2", "distance", "30", {"local": 3})
    assert record == {"profile": "default", "variant": variant.label, "algorithm": "barycentrics2",
                      "weights": "distance", "radius": "30", "params": {"local": 3.0}, "discontinuity": "geodesic",
                      "file_name": "default-barycentrics2-distance-r30-local=3.0", "n_frames": 492,
                      "faceinspect": record["faceinspect"]}
    first = (out / "dataMetrics.txt").read_text().splitlines()[0].split()
    assert len(first) == 6 and first[:3] == ["0", "0", first[2]]  # numbers from the first line on
    assert (out / "syllables.csv").read_text().startswith("syllable,")
    assert "variant.json" in capsys.readouterr().out


def test_the_documented_record_is_what_an_export_writes(tmp_path):
    from test_format_docs import DOCS, block

    documented = json.loads(block(DOCS, "{\n  \"profile\""))
    out = tmp_path / "e"
    assert main(["run", "--weights", "distance", "--radius", "30", "--export", str(out)]) == 0
    written = json.loads((out / "variant.json").read_text(encoding="utf-8"))
    assert written == documented | {"faceinspect": written["faceinspect"]}


@pytest.fixture(scope="module")
def whole_take_setup(tmp_path_factory) -> Path:
    """The default head and a take without labels (an ARKit CSV of 10 frames): one label, 'whole take'."""
    folder = tmp_path_factory.mktemp("setup")
    (folder / "take.csv").write_text("time,jawOpen\n" + "".join(f"{k * 0.04:g},{k / 10:g}\n" for k in range(10)))
    path = folder / "setup.txt"
    path.write_text("name=whole\nmeshpath=default\ncontrolpath=default\nanimation=take.csv\n"
                    "interpolation=barycentrics2\nweights=none\ndefault=1\n")
    return path


def test_resultados_keeps_a_label_with_spaces_one_field(whole_take_setup, tmp_path, capsys):
    out = tmp_path / "e"
    assert main(["run", "--setup", str(whole_take_setup), "--export", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "1 label in 1 segment;" in printed and "1 labels" not in printed
    rows = [line.split() for line in (out / "resultados.txt").read_text(encoding="utf-8").splitlines()]
    assert len(rows) == 1 and len(rows[0]) == 3 and rows[0][0] == "whole_take" and int(rows[0][2]) == 10
    assert (out / "syllables.csv").read_text().splitlines()[1].startswith("whole take,")


def test_resultados_replaces_every_whitespace_in_a_label(default_result):
    import dataclasses

    table = dataclasses.replace(default_result.syllables, syllables=["a b\tc", *default_result.syllables.syllables[1:]])
    text = format_resultados(dataclasses.replace(default_result, syllables=table))
    assert text.splitlines()[0].split()[0] == "a_b_c"
    assert all(len(line.split()) == 3 for line in text.splitlines())


def png_text(path: Path) -> dict[str, str]:
    with Image.open(path) as image:
        assert isinstance(image, PngImageFile)
        return dict(image.text)


def test_snapshots_record_their_variant_in_the_png(tmp_path):
    out = tmp_path / "s.png"
    assert main(["snapshot", "--weights", "distance", "--radius", "30", "--frame", "3", "--size", "200x200",
                 "--out", str(out)]) == 0
    assert png_text(out) == {"profile": "default", "variant": "barycentrics2 + distance r=30", "frame": "3"}
    strip = tmp_path / "strip.png"
    assert main(["strip", "--variants", "A,I", "--frame", "3", "--size", "160x160", "--out", str(strip)]) == 0
    assert png_text(strip)["variant"].splitlines() == ["ground truth", "A: barycentrics1",
                                                              f"I: {read_study()[8].variant.label}"]


def test_browser_downloads_of_an_export_say_the_variant():
    message = FileWritten("export", [Path("out") / name for name in EXPORT_FILES],
                          download_prefix="default-barycentrics2-distance-r30")
    assert [message.download_name(p) for p in message.paths][:1] == ["default-barycentrics2-distance-r30-dataMetrics.txt"]
    snapshot = FileWritten("snapshot", [Path("default-barycentrics2-f0001.png")])
    assert snapshot.download_name(snapshot.paths[0]) == "default-barycentrics2-f0001.png"


@pytest.mark.asyncio
async def test_the_inspectors_export_proposes_a_variant_complete_folder(tmp_path, monkeypatch):
    from faceinspect import paths
    from faceinspect.tui.app import FaceInspectApp

    setup = tmp_path / "setup.txt"
    setup.write_text(paths.DEFAULT_SETUP.read_text().replace("weights=none\nalpha=2\nfps=25\ndefault=1",
                                                            "weights=distance\nradius=30\nfps=25\ndefault=1", 1))
    monkeypatch.chdir(tmp_path)
    sent: list[FileWritten] = []
    shown = FaceInspectApp.on_file_written

    def recorded(self, message: FileWritten) -> None:
        sent.append(message)
        shown(self, message)

    monkeypatch.setattr(FaceInspectApp, "on_file_written", recorded)
    app = FaceInspectApp(setup=setup)
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None, timeout=120)
        assert app.result is not None and app.result.variant.weights == "distance"
        await pilot.press("e")
        await until(pilot, lambda: app.screen.query("#export-path"))
        field = app.screen.query_one("#export-path", Input)
        assert field.value == "faceinspect-export/default-barycentrics2-distance-r30"
        await pilot.press("enter")
        await until(pilot, lambda: bool(sent), timeout=60)
        assert (tmp_path / field.value / "variant.json").exists()
        assert sent[0].download_name(sent[0].paths[0]) == "default-barycentrics2-distance-r30-dataMetrics.txt"
