"""Real captures and labels, on takes and label files the project writes itself exactly as the
tools that make them do: Live Link Face CSVs (the app's header, sub-frame timecodes, CRLF), ARKit
camelCase CSVs, Praat TextGrids in both text formats and both encodings, Audacity and CSV labels.
"""

import csv
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_a_prefix

from faceinspect import paths
from faceinspect.cli.main import main
from faceinspect.io.arkit import ARKIT_NAMES
from faceinspect.io.blendshapes import load_blendshapes
from faceinspect.io.label_files import read_labels
from faceinspect.io.labels import Label
from faceinspect.io.livelinkface import parse_live_link_csv
from faceinspect.io.syllables import syllable_animation
from faceinspect.io.textgrid import parse_textgrid, read_textgrid

NAMES = load_blendshapes(paths.DEFAULT_BLENDSHAPES).names
FPS = 60
ROTATIONS = ("HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll",
             "RightEyeYaw", "RightEyePitch", "RightEyeRoll")
TAKE_SYLLABLES = ("pa", "mi", "pa", "fu", "pa")
TAKE_LABELS = ("pa", "mí", "pa", "fu", "pa")  # "pa" said three times, a non-ASCII label
START = (14, 3, 59, 50)  # the take starts ten frames before a second, mid-hour
SUBFRAME = ".207"


def take():
    """The built-in animation of five syllables at 60 fps: weights and syllable segments."""
    return syllable_animation(NAMES, TAKE_SYLLABLES, fps=FPS)


def pascal(name: str) -> str:
    return name[0].upper() + name[1:]


def timecode(frame: int) -> str:
    h, m, s, f = START
    total = ((h * 60 + m) * 60 + s) * FPS + f + frame
    f = total % FPS
    s = total // FPS
    return f"{s // 3600:02d}:{s // 60 % 60:02d}:{s % 60:02d}:{f:02d}{SUBFRAME}"


def ordered_weights(anim) -> np.ndarray:
    """The animation's weights in ARKit's (Live Link Face's) column order."""
    lookup = {n.lower(): i for i, n in enumerate(anim.names)}
    return anim.weights[:, [lookup[n.lower()] for n in ARKIT_NAMES]]


def live_link_text(anim) -> str:
    """As the iPhone app exports a take: 63 fields, BlendShapeCount 61, CRLF line ends."""
    header = ["Timecode", "BlendShapeCount", *(pascal(n) for n in ARKIT_NAMES), *ROTATIONS]
    rows = [",".join(header)]
    rng = np.random.default_rng(9)
    for k, w in enumerate(ordered_weights(anim)):
        rotations = rng.normal(0, 0.05, len(ROTATIONS))
        rows.append(",".join([timecode(k), "61", *(repr(float(x)) for x in w), *(f"{r:.6f}" for r in rotations)]))
    return "\r\n".join(rows) + "\r\n"


def camel_csv_text(anim) -> str:
    rows = [",".join(["time", *ARKIT_NAMES])]
    for k, w in enumerate(ordered_weights(anim)):
        rows.append(",".join([repr(k / FPS), *(repr(float(x)) for x in w)]))
    return "\n".join(rows) + "\n"


def praat_number(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(float(x))


def praat_string(text: str) -> str:
    return '"' + text.replace('"', '""') + '"'


def contiguous(segments, xmax):
    """Praat's interval tiers cover their whole domain: empty intervals fill the gaps."""
    out, t = [], 0.0
    for seg in segments:
        if seg.start > t:
            out.append(Label(t, seg.start, ""))
        out.append(seg)
        t = seg.end
    if t < xmax:
        out.append(Label(t, xmax, ""))
    return out


def textgrid_text(tiers, xmax, short=False) -> str:
    """``tiers``: (class, name, items) with Label items (points: start == end). Long format as
    Praat's "Save as text file" writes it (4-space indents, a space after every value); short
    format as "Save as short text file"."""
    out = ['File type = "ooTextFile"', 'Object class = "TextGrid"', ""]
    if short:
        out += ["0", praat_number(xmax), "<exists>", str(len(tiers))]
        for kind, name, items in tiers:
            out += [praat_string(kind), praat_string(name), "0", praat_number(xmax), str(len(items))]
            for item in items:
                if kind == "IntervalTier":
                    out += [praat_number(item.start), praat_number(item.end), praat_string(item.text)]
                else:
                    out += [praat_number(item.start), praat_string(item.text)]
        return "\n".join(out) + "\n"
    out += ["xmin = 0 ", f"xmax = {praat_number(xmax)} ", "tiers? <exists> ", f"size = {len(tiers)} ", "item []: "]
    for i, (kind, name, items) in enumerate(tiers, start=1):
        out += [f"    item [{i}]:", f"        class = {praat_string(kind)} ", f"        name = {praat_string(name)} ",
                "        xmin = 0 ", f"        xmax = {praat_number(xmax)} "]
        if kind == "IntervalTier":
            out.append(f"        intervals: size = {len(items)} ")
            for j, item in enumerate(items, start=1):
                out += [f"        intervals [{j}]:", f"            xmin = {praat_number(item.start)} ",
                        f"            xmax = {praat_number(item.end)} ", f"            text = {praat_string(item.text)} "]
        else:
            out.append(f"        points: size = {len(items)} ")
            for j, item in enumerate(items, start=1):
                out += [f"        points [{j}]:", f"            number = {praat_number(item.start)} ",
                        f"            mark = {praat_string(item.text)} "]
    return "\n".join(out) + "\n"


def take_tiers(anim):
    xmax = anim.n_frames / FPS
    syllables = [Label(label.start, label.end, text) for label, text in zip(anim.labels, TAKE_LABELS, strict=True)]
    words = [
        Label(anim.labels[0].start, anim.labels[1].end, "pa mí"),
        Label(anim.labels[2].start, anim.labels[4].end, 'pa "fu" pa'),
    ]
    return xmax, [("IntervalTier", "sílabas", contiguous(syllables, xmax)),
                  ("TextTier", "bell", [Label(0.5, 0.5, "ding")]),
                  ("IntervalTier", "words", contiguous(words, xmax))]


def write_textgrid(path: Path, anim, short=False, utf16=False, little_endian=False) -> Path:
    xmax, tiers = take_tiers(anim)
    text = textgrid_text(tiers, xmax, short)
    # Praat writes UTF-16 with a byte-order mark when a label is not ASCII.
    if utf16:
        data = b"\xff\xfe" + text.encode("utf-16-le") if little_endian else b"\xfe\xff" + text.encode("utf-16-be")
    else:
        data = text.encode("utf-8")
    path.write_bytes(data)
    return path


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
    read = read_animation(take_folder / "take.csv", NAMES)
    assert read.kind == "blendshapes" and read.n_frames == anim.n_frames and read.warnings == []
    np.testing.assert_allclose(read.times, np.arange(anim.n_frames) / FPS, atol=1e-12)
    assert read.weights is not None  # (numpy 1.26's stubs, which the blender extra brings, take no None)
    np.testing.assert_array_equal(read.weights, anim.weights)  # the head's order, exactly


def test_timecodes_give_the_times_sub_frames_included():
    header = "Timecode,BlendShapeCount,JawOpen\n"
    rows = "09:59:59:59.500,1,0.1\n10:00:00:00.250,1,0.2\n10:00:00:02.000,1,0.3\n"
    anim = parse_live_link_csv(header + rows, "t.csv", NAMES, fps=60)
    np.testing.assert_allclose(anim.times, [0, 0.75 / 60, 2.5 / 60])
    assert len(anim.warnings) == 1 and "51 ARKit blendshape(s), weight 0" in anim.warnings[0]
    at_30 = parse_live_link_csv(header + rows.replace(":59.500", ":29.500"), "t.csv", NAMES, fps=30)
    np.testing.assert_allclose(at_30.times, [0, 0.75 / 30, 2.5 / 30])


def test_header_names_match_in_any_case():
    lower = "timecode,blendshapecount,jawopen,MOUTHCLOSE,headyaw\n00:00:00:00,2,0.5,0.25,3\n"
    anim = parse_live_link_csv(lower, "t.csv", NAMES)
    assert anim.weights is not None
    assert anim.weights[0, NAMES.index("jawOpen")] == 0.5 and anim.weights[0, NAMES.index("mouthClose")] == 0.25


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


def test_mediapipe_blendshape_csv_with_a_frame_column():
    from faceinspect.io.arkit_csv import parse_arkit_csv

    text = "frame,_neutral,jawOpen,mouthSmileLeft\n0,0.9,0.1,0\n1,0.8,0.2,0.05\n3,0.7,0.3,0.1\n"
    anim = parse_arkit_csv(text, "mp.csv", NAMES, fps=30)
    np.testing.assert_allclose(anim.times, [0, 1 / 30, 3 / 30])
    assert anim.weights is not None
    assert anim.weights[2, NAMES.index("jawOpen")] == 0.3
    assert sum("no column for 50 ARKit" in w for w in anim.warnings) == 1


# -- TextGrids -------------------------------------------------------------------------------------
@pytest.mark.parametrize("short", [False, True], ids=["long", "short"])
@pytest.mark.parametrize("utf16", [False, True], ids=["utf8", "utf16"])
def test_textgrid_both_formats_both_encodings(tmp_path, short, utf16):
    anim = take()
    path = write_textgrid(tmp_path / "t.TextGrid", anim, short, utf16)
    raw = path.read_bytes()
    assert raw.startswith(b"\xfe\xff") == utf16
    if utf16:
        little = write_textgrid(tmp_path / "le.TextGrid", anim, short, utf16, little_endian=True)
        assert read_textgrid(little) == read_textgrid(path)
    if not short:
        assert b'item []: ' in raw.replace(b"\x00", b"")
    tiers = read_textgrid(path)
    assert [(t.name, t.kind) for t in tiers] == [("sílabas", "IntervalTier"), ("bell", "TextTier"), ("words", "IntervalTier")]
    labels = read_labels(path)  # the first interval tier; empty intervals are not segments
    assert [label.text for label in labels] == list(TAKE_LABELS)
    assert [(label.start, label.end) for label in labels] == [(label.start, label.end) for label in anim.labels]
    assert [label.text for label in read_labels(path, "words")] == ["pa mí", 'pa "fu" pa']
    lines = (raw[2:].decode("utf-16-be") if utf16 else raw.decode()).splitlines()
    assert tiers[1].line is not None
    assert lines[tiers[1].line - 1].strip() in ('class = "TextTier"', '"TextTier"')


def test_labels_as_audacity_and_csv(tmp_path):
    audacity = tmp_path / "l.txt"
    audacity.write_text("0.1\t0.3\tpa\n\\\t0\t0\n0.3\t0.5\tmí\n", encoding="utf-8")
    assert read_labels(audacity) == [Label(0.1, 0.3, "pa"), Label(0.3, 0.5, "mí")]
    table = tmp_path / "l.csv"
    table.write_text("start,end,label\n0.1,0.3,pa\n0.3,0.5,\"pa, mí\"\n", encoding="utf-8")
    assert read_labels(table) == [Label(0.1, 0.3, "pa"), Label(0.3, 0.5, "pa, mí")]
    table.write_text("0.1,0.3,pa\n", encoding="utf-8")
    assert read_labels(table) == [Label(0.1, 0.3, "pa")]


# -- per-label tables ----------------------------------------------------------------------------------
def test_a_label_said_several_times_is_one_row_over_its_segments():
    from faceinspect.metrics.aggregate import per_syllable

    times = np.arange(10) * 0.1
    rough = np.arange(10, dtype=float)
    labels = [Label(0.1, 0.3, "pa"), Label(0.3, 0.4, "mí"), Label(0.6, 0.8, "pa")]
    table = per_syllable(labels, times, {"roughness": rough, "lve_mm2": 2 * rough})
    assert table.syllables == ["pa", "mí"]
    assert table.n_frames.tolist() == [4, 1] and table.n_segments.tolist() == [2, 1]
    assert table.mean_roughness.tolist() == [np.mean([1, 2, 6, 7]), 3.0]
    assert table.extra["lve_mm2"].tolist() == [2 * np.mean([1, 2, 6, 7]), 6.0]
    assert table.frames_outside == 5  # frames 0, 4, 5, 8, 9
    assert table.segments is not None
    assert table.segments.labels == ["pa", "mí", "pa"] and table.segments.n_frames.tolist() == [2, 1, 2]
    assert table.segments.mean_roughness.tolist() == [1.5, 3.0, 6.5]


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


@pytest.mark.parametrize("short", [False, True], ids=["long", "short"])
def test_a_truncated_textgrid_is_an_error_never_fewer_labels(short):
    from faceinspect.errors import InputError

    xmax, tiers = take_tiers(take())
    text = textgrid_text(tiers, xmax, short)
    full = parse_textgrid(text, "t.TextGrid")
    for cut in range(1, len(text) - 1):
        try:
            parsed = parse_textgrid(text[:cut], "t.TextGrid")
        except InputError:
            continue
        assert parsed == full, f"cut at {cut} read as fewer labels"


def test_a_truncated_take_is_an_error_or_its_first_frames():
    from faceinspect.errors import InputError
    from faceinspect.io.arkit_csv import parse_arkit_csv

    anim = take()
    read = 0
    for text, parse, last in ((live_link_text(anim)[:8000], parse_live_link_csv, None),  # ends with a rotation
                              (camel_csv_text(anim)[:8000], parse_arkit_csv, NAMES.index(ARKIT_NAMES[-1]))):
        full = parse(text[: text.rindex("\n") + 1], "t.csv", NAMES)
        for cut in range(0, len(text), 5):
            try:
                parsed = parse(text[:cut], "t.csv", NAMES)
            except InputError:
                continue
            assert_a_prefix(parsed, full, last)
            read += 1
    assert read > 0  # some cuts fall between rows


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
