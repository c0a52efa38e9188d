"""Real captures and labels end to end, through ``faceinspect run``, on takes and label files
written exactly as the tools that make them do (tests/captures.py): a Live Link Face take and its
camelCase twin, TextGrid and Audacity labels, perceptual scores joined by label, and every bad
input a one-line error naming its file and line. Each reader's own tests are in the file named
after it (tests/test_livelinkface.py, tests/test_textgrid.py, ...).
"""

import csv
from pathlib import Path

import numpy as np
import pytest
from captures import (
    FPS,
    TAKE_LABELS,
    camel_csv_text,
    live_link_text,
    take,
    take_tiers,
    textgrid_text,
    write_textgrid,
)
from helpers import HEAD_NAMES

from faceinspect.cli.main import main
from faceinspect.io.labels import Label
from faceinspect.io.textgrid import parse_textgrid


def flat(text: str) -> str:
    """The CLI's summary table as one line of words (rich wraps cells at the terminal width)."""
    return " ".join(text.replace("│", " ").split())


def write_setup(folder: Path, animation: str, labels: str | None = None, extra: str = "") -> Path:
    lines = ["name=take", "meshpath=default", "controlpath=default", f"animation={animation}"]
    if labels:
        lines.append(f"labels={labels}")
    lines += ["interpolation=barycentrics2", "weights=none", "alpha=2"]
    path = folder / "setup.txt"
    path.write_text("\n".join(lines) + "\n" + extra)
    return path


@pytest.fixture(scope="module")
def take_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("take")
    anim = take()
    (folder / "take.csv").write_bytes(live_link_text(anim).encode("ascii"))
    (folder / "camel.csv").write_text(camel_csv_text(anim))
    write_textgrid(folder / "take.TextGrid", anim, short=False, utf16=True)
    return folder


# -- Live Link Face ------------------------------------------------------------------------------
def test_live_link_take_as_the_app_writes_it(take_folder):
    from faceinspect.io.animation_files import read_animation

    anim = take()
    text = (take_folder / "take.csv").read_bytes().decode()
    assert text.startswith("Timecode,BlendShapeCount,EyeBlinkLeft,EyeLookDownLeft,") and "\r\n" in text
    assert len(text.splitlines()[0].split(",")) == 63 and text.splitlines()[1].startswith("14:03:59:50.207,61,")
    read = read_animation(take_folder / "take.csv", HEAD_NAMES)
    assert read.kind == "blendshapes" and read.n_frames == anim.n_frames and read.warnings == []
    np.testing.assert_allclose(read.times, np.arange(anim.n_frames) / FPS, atol=1e-12)
    assert read.weights is not None  # (numpy 1.26's stubs, which the blender extra brings, take no None)
    np.testing.assert_array_equal(read.weights, anim.weights)  # the head's order, exactly


def test_camel_case_csv_gives_the_same_per_frame_roughness_as_the_live_link_take(take_folder):
    from faceinspect.engine.loading import load_scene
    from faceinspect.engine.run import Engine
    from faceinspect.engine.variant import Variant

    results = []
    for name in ("take.csv", "camel.csv"):
        folder = take_folder / name.split(".")[0]
        folder.mkdir(exist_ok=True)
        scene = load_scene(write_setup(folder, f"../{name}"))
        results.append(Engine(scene).run(Variant.create()))
    live, camel = results
    np.testing.assert_allclose(live.times, camel.times, atol=1e-12)
    np.testing.assert_array_equal(live.summary, camel.summary)
    np.testing.assert_array_equal(live.per_lip, camel.per_lip)
    assert live.summary[:, 2].max() > live.summary[0, 2]  # the take moves the lips


# -- labels through the run ------------------------------------------------------------------------
def test_run_with_a_textgrid_end_to_end(take_folder, tmp_path, capsys):
    setup = write_setup(take_folder, "take.csv", "take.TextGrid")
    out = tmp_path / "export"
    assert main(["run", "--setup", str(setup), "--export", str(out)]) == 0
    captured = capsys.readouterr()
    n = take().n_frames
    data = (out / "dataMetrics.txt").read_text(encoding="utf-8").splitlines()
    assert len(data) == 19 * n
    summary = [line.split() for line in data if line.split()[2] == "-1"]
    assert [int(r[0]) for r in summary] == list(range(n))
    assert [r[1] for r in summary] == [f"{k / FPS:g}" for k in range(n)]  # from 0 in steps of 1/fps
    resultados = [line.split() for line in (out / "resultados.txt").read_text(encoding="utf-8").splitlines()]
    assert [r[0] for r in resultados] == ["pa", "mí", "fu"]
    times = np.array([float(r[1]) for r in summary])
    roughness = np.array([float(r[5]) for r in summary])
    segments = take().labels
    pa = np.zeros(n, bool)
    for s in (0, 2, 4):
        pa |= (times >= segments[s].start - 1e-9) & (times < segments[s].end - 1e-9)
    assert int(resultados[0][2]) == pa.sum() and float(resultados[0][1]) == pytest.approx(roughness[pa].mean(), rel=1e-4)
    rows = list(csv.DictReader((out / "syllables.csv").open(encoding="utf-8")))
    assert [(r["syllable"], r["n_segments"]) for r in rows] == [("pa", "3"), ("mí", "1"), ("fu", "1")]
    assert "lve_mm2" in rows[0] and "animation_recognition_pct" not in rows[0]  # "mí" is not in the thesis' table
    seg_rows = list(csv.DictReader((out / "segments.csv").open(encoding="utf-8")))
    assert [r["label"] for r in seg_rows] == list(TAKE_LABELS)
    assert list(seg_rows[0])[:5] == ["label", "start_s", "end_s", "n_frames", "mean_roughness"] and "lve_mm2" in seg_rows[0]
    inside = sum(int(r["n_frames"]) for r in seg_rows)
    assert f"{n - inside} frames outside every segment" in flat(captured.out)
    assert "3 labels in 5 segments (tier sílabas)" in flat(captured.out)
    assert "warning" not in captured.err


def test_another_tier_and_a_clipped_label_track(take_folder, tmp_path, capsys):
    anim = take()
    labels = take_folder / "long.txt"
    end = anim.n_frames / FPS
    labels.write_text(f"0.1\t0.5\tpa\n0.5\t{end + 0.5}\tpi\n{end + 0.6}\t{end + 1}\tpu\n")
    setup = write_setup(take_folder, "take.csv", "long.txt")
    assert main(["run", "--setup", str(setup), "--export", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert err.count("warning") == 1 and "clipped" in err and "1 label(s) after its end dropped" in err
    assert [line.split()[0] for line in (tmp_path / "a" / "resultados.txt").read_text().splitlines()] == ["pa", "pi"]
    setup = write_setup(take_folder, "take.csv", "take.TextGrid", "labeltier=words\n")
    assert main(["run", "--setup", str(setup), "--export", str(tmp_path / "b")]) == 0
    rows = (tmp_path / "b" / "resultados.txt").read_text(encoding="utf-8").splitlines()
    # one whitespace-free field per label (docs/formats.md): a reader may split on whitespace
    assert [r.split()[0] for r in rows] == ["pa_mí", 'pa_"fu"_pa'] and all(len(r.split()) == 3 for r in rows)


def test_a_take_without_labels_is_one_whole_take_row(take_folder, tmp_path, capsys):
    setup = write_setup(take_folder, "take.csv")
    assert main(["run", "--setup", str(setup), "--export", str(tmp_path / "w")]) == 0
    out = flat(capsys.readouterr().out)
    rows = (tmp_path / "w" / "resultados.txt").read_text().splitlines()
    assert len(rows) == 1 and rows[0].split()[::2] == ["whole_take", str(take().n_frames)]
    assert "no variance (one label)" in out and "0 frames outside every segment" in out


def test_perceptual_scores_join_by_label(take_folder, tmp_path):
    scores = take_folder / "scores.csv"
    scores.write_text("syllable,animation_recognition_pct,real_video_recognition_pct\nmí,50,90\npa,80,95\nfu,60,65\n",
                      encoding="utf-8")
    setup = write_setup(take_folder, "take.csv", "take.TextGrid", "perceptual=scores.csv\n")
    assert main(["run", "--setup", str(setup), "--export", str(tmp_path / "p")]) == 0
    rows = {r["syllable"]: r for r in csv.DictReader((tmp_path / "p" / "syllables.csv").open(encoding="utf-8"))}
    assert rows["mí"]["animation_recognition_pct"] == "50" and rows["mí"]["difficult_animation"] == "1"
    assert rows["pa"]["difficult_animation"] == "0" and "predicted_difficult" in rows["fu"]


# -- every bad input: one line naming the file and the line, exit code 2 -----------------------------
def _replace_line(text: str, number: int, line: str) -> str:
    lines = text.split("\r\n")
    lines[number - 1] = line
    return "\r\n".join(lines)


def _take_text():
    return live_link_text(take())


def _bad_take(kind: str) -> tuple[str, int]:
    text = _take_text()
    rows = text.split("\r\n")
    if kind == "fields":
        return _replace_line(text, 5, rows[4].rsplit(",", 1)[0]), 5
    if kind == "backwards":
        return _replace_line(text, 7, rows[2]), 7
    if kind == "number":
        fields = rows[9].split(",")
        fields[20] = "nan?"
        return _replace_line(text, 10, ",".join(fields)), 10
    if kind == "timecode":
        return _replace_line(text, 4, "14:03:59:xx.207" + rows[3][15:]), 4
    if kind == "frame-rate":
        return _replace_line(text, 3, "14:03:59:75.207" + rows[2][15:]), 3
    if kind == "unknown":
        return text.replace("JawOpen", "JawOpened", 1), 1
    raise ValueError(kind)


def _run_expecting(tmp_path, capsys, setup: Path, file: Path, line: int, *words):
    code = main(["run", "--setup", str(setup), "--export", str(tmp_path / "never")])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert err.startswith(f"faceinspect: error: {file}:{line}: "), err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    for word in words:
        assert word in err, err
    assert not (tmp_path / "never").exists()


@pytest.mark.parametrize("kind, words", [
    ("fields", ["expected 63 fields"]), ("backwards", ["goes back in time"]), ("number", ["column MouthClose", "nan?"]),
    ("timecode", ["HH:MM:SS:FF.fff"]), ("frame-rate", ["not below the frame rate 60"]), ("unknown", ["'JawOpened'"]),
])
def test_bad_live_link_takes(tmp_path, capsys, kind, words):
    text, line = _bad_take(kind)
    take_path = tmp_path / "bad.csv"
    take_path.write_bytes(text.encode())
    _run_expecting(tmp_path, capsys, write_setup(tmp_path, "bad.csv"), take_path.resolve(), line, *words)


@pytest.mark.parametrize("body, line, words", [
    ("time,jawOpen,mouthSmile\n0,0.1,0.2\n", 1, ["unknown column 'mouthSmile'"]),
    ("time,jawOpen\n0,0.1\n0.1,abc\n", 3, ["column jawOpen", "'abc'"]),
    ("time,jawOpen\n0,0.1\n0.2,0.1\n0.1,0.2\n", 4, ["goes back in time"]),
    ("time,jawOpen\n0,0.1\n0.1\n", 3, ["expected 2 fields"]),
    ("frame,jawOpen\n0,0.1\n1.5,0.2\n", 3, ["whole frame number"]),
    ("time,jawOpen,JAWOPEN\n0,0.1,0.1\n", 1, ["given twice"]),
    ("time,jawOpn\n0,0.1\n", 1, ["unknown", "'jawOpn'"]),  # read as the mask's AU track: names it too
])
def test_bad_arkit_csvs(tmp_path, capsys, body, line, words):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    _run_expecting(tmp_path, capsys, write_setup(tmp_path, "bad.csv"), path.resolve(), line, *words)


def test_a_missing_arkit_name_is_listed_once_on_stderr(tmp_path, capsys):
    (tmp_path / "few.csv").write_text("time,jawOpen,mouthClose\n0,0.1,0\n0.04,0.3,0.1\n")
    assert main(["run", "--setup", str(write_setup(tmp_path, "few.csv")), "--export", str(tmp_path / "e")]) == 0
    err = capsys.readouterr().err
    assert err.count("no column for 50 ARKit blendshape(s), weight 0") == 1 and "eyeBlinkLeft" in err


def test_bad_label_files(take_folder, tmp_path, capsys):
    anim = take()
    for short in (False, True):
        grid = write_textgrid(tmp_path / f"t{short}.TextGrid", anim, short=short)
        setup = write_setup(tmp_path, str((take_folder / "take.csv").resolve()), grid.name, "labeltier=bell\n")
        tiers = parse_textgrid(grid.read_text(), grid)
        assert tiers[1].line is not None
        _run_expecting(tmp_path, capsys, setup, grid.resolve(), tiers[1].line, "'bell' is a point tier", "sílabas, words")
        setup = write_setup(tmp_path, str((take_folder / "take.csv").resolve()), grid.name, "labeltier=phones\n")
        _run_expecting(tmp_path, capsys, setup, setup, 9, "labeltier: no tier named 'phones'")
    late = tmp_path / "late.txt"
    late.write_text("30\t31\tpa\n")
    setup = write_setup(tmp_path, str((take_folder / "take.csv").resolve()), "late.txt")
    _run_expecting(tmp_path, capsys, setup, setup, 5, "no label overlaps the animation")
    table = tmp_path / "bad.csv"
    table.write_text("start,end,label\n0,0.5,pa\n0.5,x,pi\n")
    setup = write_setup(tmp_path, str((take_folder / "take.csv").resolve()), "bad.csv")
    _run_expecting(tmp_path, capsys, setup, table.resolve(), 3, "start and end in seconds")
    table.write_text("start,end,label\n0,0.5\n")
    _run_expecting(tmp_path, capsys, setup, table.resolve(), 2, "expected 3 fields")
    points = tmp_path / "points.TextGrid"
    points.write_text(textgrid_text([("TextTier", "bell", [Label(0.5, 0.5, "ding")])], 1.0))
    setup = write_setup(tmp_path, str((take_folder / "take.csv").resolve()), "points.TextGrid")
    _run_expecting(tmp_path, capsys, setup, points.resolve(), 10, "only point tiers")  # its class line


def test_a_truncated_textgrid_through_the_cli(take_folder, tmp_path, capsys):
    xmax, tiers = take_tiers(take())
    setup = write_setup(tmp_path, str((take_folder / "take.csv").resolve()), "cut.TextGrid")
    grid = tmp_path / "cut.TextGrid"
    text = textgrid_text(tiers, xmax)
    grid.write_text(text[:text.index("intervals [3]")], encoding="utf-8")
    _run_expecting(tmp_path, capsys, setup, grid.resolve(), 7, "declares 3 tiers but has 1")  # 'size = 3 '
    text = textgrid_text(tiers[:1], xmax)
    cut = text[:text.index("intervals [3]")]
    grid.write_text(cut, encoding="utf-8")
    lines = cut.splitlines()
    line = next(n for n, text in enumerate(lines, start=1) if text.startswith("        intervals: size = "))
    size = int(lines[line - 1].split("=")[1])
    assert size > 2
    _run_expecting(tmp_path, capsys, setup, grid.resolve(), line, f"declares {size} intervals but has 2")
