"""Property-based fuzzing of every reader (issue 14): whatever the bytes, a reader returns data
that satisfies its documented ranges or raises InputError naming the file, nothing else. Each
reader gets FUZZ_EXAMPLES generated inputs; these tests are marked ``slow`` (CI runs them;
``pytest -m 'not slow'`` skips them while developing). Round-trip properties for every reader
that has a writer follow."""

from __future__ import annotations

import codecs
import csv
import io
import itertools
import json
import os
import re
import tempfile
from pathlib import Path

import numpy as np
import pytest
from captures import ROTATIONS as LLF_ROTATIONS
from captures import textgrid_text
from helpers import audacity_track
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from faceinspect.errors import InputError
from faceinspect.io.animation import parse_fau, read_npz_animation
from faceinspect.io.animation_files import read_animation
from faceinspect.io.arkit import ARKIT_NAMES
from faceinspect.io.arkit_csv import parse_arkit_csv
from faceinspect.io.atomic import read_text
from faceinspect.io.blendshapes import load_blendshapes
from faceinspect.io.checks import MAX_COORDINATE, MAX_TIME_S, MAX_WEIGHT
from faceinspect.io.label_files import read_labels
from faceinspect.io.labels import Label, parse_labels
from faceinspect.io.livelinkface import parse_live_link_csv
from faceinspect.io.mesh import load_head, load_mesh_arrays
from faceinspect.io.perceptual import read_perceptual, read_syllable_roughness
from faceinspect.io.registration import (
    SavedRegistration,
    format_registration,
    parse_registration,
    read_registration,
)
from faceinspect.io.setup import read_setup
from faceinspect.io.textgrid import read_textgrid, tier_labels
from faceinspect.io.validate import (
    read_json_object,
    validate_control_sidecar,
    validate_head_sidecar,
)
from faceinspect.io.wfm import Unit, Wireframe, format_wfm, parse_wfm, read_wfm

FUZZ_EXAMPLES = int(os.environ.get("FACEINSPECT_FUZZ_EXAMPLES", "5000"))
FUZZ = settings(max_examples=FUZZ_EXAMPLES, deadline=None, database=None, derandomize=False,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])
ROUND_TRIP = settings(max_examples=300, deadline=None, database=None)
_FOLDER = Path(tempfile.mkdtemp(prefix="faceinspect-fuzz-"))
NAMES = ("jawOpen", "mouthClose", "mouthSmileLeft")


def _file(name: str, data: bytes) -> Path:
    path = _FOLDER / name
    path.write_bytes(data)
    return path


def _rejects_cleanly(func, *args, name: str | None = None):
    """``func(*args)``, or None if it raised an InputError (naming ``name`` when given)."""
    try:
        return func(*args)
    except InputError as exc:
        if name is not None:
            assert exc.path is not None and exc.path.name == name, str(exc)
        assert "\n" not in str(exc), str(exc)
        return None


def _mutated(seed: bytes):
    """Bytes near a valid file: cut, spliced, with bytes flipped, inserted or repeated."""
    return st.one_of(
        st.integers(0, len(seed)).map(lambda k: seed[:k]),
        st.tuples(st.integers(0, len(seed) - 1), st.integers(0, 255)).map(
            lambda t: seed[: t[0]] + bytes([t[1]]) + seed[t[0] + 1 :]
        ),
        st.tuples(st.integers(0, len(seed)), st.binary(max_size=40)).map(lambda t: seed[: t[0]] + t[1] + seed[t[0] :]),
        st.tuples(st.integers(0, len(seed)), st.integers(0, len(seed))).map(lambda t: seed[: min(t)] + seed[max(t) :]),
        st.binary(max_size=200),
    )


def _text_from(alphabet: str, tokens: tuple[str, ...] = (), max_size: int = 300):
    pieces = st.sampled_from(
        list(alphabet) + list(tokens) + ["\ufeff", "\r\n", "\t", "nan", "inf", "1e308", "-0", "9" * 400, "é"]
    )
    return st.lists(pieces, max_size=max_size // 3).map("".join)


# Numbers as a file may spell them: every float, exponents, signs, digit strings too long for
# int(), spellings Python's float() takes (underscores, other scripts' digits) and non-numbers.
NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**20), 10**20).map(str),
    st.sampled_from(
        ["-0", "1e-05", "1E5", "99", "999999999", "nan", "-inf", "9" * 5000, "1" + "0" * 400, "0x10", "1_0", "١٢", "", " 1 "]
    ),
)
_NUMBER = re.compile(r"-?[\d.]+(?:[eE][-+]?\d+)?")


def _renumbered(seed: str):
    """``seed`` with one to three of its numbers replaced by NUMBER_TEXT: structure kept, so the
    number checks behind the structure checks get exercised."""
    spans = [m.span() for m in _NUMBER.finditer(seed)]

    def replaced(picks: list[tuple[int, str]]) -> str:
        text = seed
        for index, number in sorted(dict(picks).items(), reverse=True):
            start, end = spans[index]
            text = text[:start] + number + text[end:]
        return text

    return st.lists(st.tuples(st.integers(0, len(spans) - 1), NUMBER_TEXT), min_size=1, max_size=3).map(replaced)


def _outcome(result) -> None:
    event("read" if result is not None else "rejected with an InputError")


def _finite(*arrays) -> bool:
    return all(np.all(np.isfinite(np.asarray(a, float))) for a in arrays)


# -- text readers -----------------------------------------------------------------------------------
SETUP_SEED = (b"name=t\ndefault=1\nmeshpath=default\nposition=0 1 2\nrotation=0 90 0\nalpha=2\nfps=25\nradius=50%\nrings=2\n"
              b"reach=3\nlipvertices=7 8 31\n\nname=u\ninterpolation=rbf\nepsilon=0.1\n")


@pytest.mark.slow
@FUZZ
@given(
    st.one_of(
        _mutated(SETUP_SEED),
        _text_from("=#% .-0123456789\n", ("name", "alpha", "fps", "radius", "position", "default", "lipvertices", "rings")).map(
            str.encode
        ),
    )
)
def test_fuzz_setup(data):
    setup = _rejects_cleanly(read_setup, _file("s.txt", data), name="s.txt")
    if setup is not None:
        from faceinspect.engine.profiles import check_parameters

        for profile in setup.profiles:
            for key in ("fps", "position", "rotation", "reach"):
                if profile.get(key) is not None:
                    assert _finite(profile.get(key))
            # algorithm parameters (alpha...) are kept as written; the registry checks them
            try:
                checked = check_parameters(profile)
            except InputError as exc:
                assert exc.path == profile.path and exc.line is not None
            else:
                assert all(_finite(v) for v in checked.values() if isinstance(v, (int, float)))


@pytest.fixture(scope="module")
def wfm_seed(candide_path) -> bytes:
    return candide_path.read_bytes()[:6000]  # the head of the real file: vertices, then a cut


SMALL_WFM = (
    b"# VERTEX LIST:\n4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n# FACE LIST:\n2\n0 1 2\n0 2 3\n# ANIMATION UNITS LIST:\n1\n# jaw\n2\n"
    b"0 0 -1 0\n1 0 -1 0\n# SHAPE UNITS LIST:\n0\n# ANIMATION PARAMETERS:\n0.5\n# GLOBAL MOTION:\nrotation 0 0 0\nscale 1\n"
    b"translation 0 0 0\n# END OF FILE\n"
)


@pytest.mark.slow
@FUZZ
@given(
    st.one_of(
        _mutated(SMALL_WFM),
        _text_from(
            "#0123456789 .-\n:",
            ("VERTEX LIST", "FACE LIST", "END OF FILE", "ANIMATION UNITS LIST", "GLOBAL MOTION", "scale", "# jaw"),
        ).map(str.encode),
    )
)
def test_fuzz_wfm(data):
    wire = _rejects_cleanly(read_wfm, _file("c.wfm", data), name="c.wfm")
    if wire is not None:
        assert _finite(wire.vertices) and np.abs(wire.vertices).max(initial=0) <= MAX_COORDINATE
        assert wire.faces.ndim == 2 and (
            wire.faces.size == 0 or (wire.faces.min() >= 0 and wire.faces.max() < len(wire.vertices))
        )
        for unit in wire.animation_units + wire.shape_units:
            assert _finite(unit.deltas) and np.all(unit.vertices < len(wire.vertices))


@pytest.mark.slow
@FUZZ
@given(data=st.data())
def test_fuzz_real_wfm_mutations(wfm_seed, data):
    blob = data.draw(_mutated(wfm_seed))
    _rejects_cleanly(read_wfm, _file("r.wfm", blob), name="r.wfm")


LABELS_SEED = b"0.000000\t0.480000\tpa\n0.48\t0.96\tpi\n\\\t1.0\t2.0\n1.2 1.5 ku\n"


@pytest.mark.slow
@FUZZ
@given(st.one_of(_mutated(LABELS_SEED), _text_from("0123456789.\t\n -pa\\e").map(str.encode)))
def test_fuzz_labels(data):
    labels = _rejects_cleanly(read_labels, _file("l.txt", data), name="l.txt")
    if labels is not None:
        assert labels and all(np.isfinite([label.start, label.end]).all() and 0 <= label.start <= label.end for label in labels)


REGISTRATION_SEED = format_registration(
    SavedRegistration(231.5, np.eye(3), np.array([0, 668.2, 121.0]), np.array([0.0, 0.12]), 2.3)
).encode()


@pytest.mark.slow
@FUZZ
@given(
    st.one_of(
        _mutated(REGISTRATION_SEED),
        _text_from("=#0123456789 .-e\n", ("scale", "rotation", "translation", "shape_parameters", "rms_mm")).map(str.encode),
    )
)
def test_fuzz_registration(data):
    reg = _rejects_cleanly(read_registration, _file("r.txt", data), 2, name="r.txt")
    if reg is not None:
        assert reg.scale > 0 and _finite(reg.rotation, reg.translation, reg.shape_parameters)


PERCEPTUAL_SEED = b"syllable,animation_recognition_pct,real_video_recognition_pct\npa,66.67,91.67\npi,100,100\n\"ku\",0,5\n"


@pytest.mark.slow
@FUZZ
@given(
    st.one_of(
        _mutated(PERCEPTUAL_SEED),
        _text_from('syllabe_ntiomcrgp,0123456789.\n-"', ("syllable,animation_recognition_pct,real_video_recognition_pct\n",)).map(
            str.encode
        ),
    )
)
def test_fuzz_perceptual(data):
    table = _rejects_cleanly(read_perceptual, _file("p.csv", data), name="p.csv")
    if table is not None:
        assert np.all((table.animation >= 0) & (table.animation <= 100)) and np.all(
            (table.real_video >= 0) & (table.real_video <= 100)
        )


ROUGHNESS_SEED = b"syllable,n_frames,mean_roughness,lve\npa,12,0.0123,1.5\npi,12,0.02,\"1\"\n"


@pytest.mark.slow
@FUZZ
@given(
    st.one_of(
        _mutated(ROUGHNESS_SEED),
        _text_from('syllabe_mnrougph,0123456789.\n-"', ("syllable,mean_roughness\n", "mean_roughness,syllable\n")).map(
            str.encode
        ),
    )
)
def test_fuzz_syllable_roughness(data):
    out = _rejects_cleanly(read_syllable_roughness, _file("r.csv", data), name="r.csv")
    if out is not None:
        names, values = out
        assert len(names) == len(values) > 0 and _finite(values)


FAU_SEED = b"# t a0 a1\n0 0.1 0.2\n0.04 0.3 0.4\n0.08, 0.5, -0.1\n"
FAU_CSV_SEED = b"time,Jaw drop,Lip stretcher\n0,0.1,0.2\n0.04,0.3,0.4\n"


@pytest.mark.slow
@FUZZ
@given(
    st.one_of(
        _mutated(FAU_SEED),
        _mutated(FAU_CSV_SEED),
        _text_from("0123456789 .,-\n#e", ("time", "Jaw drop", "Lip stretcher")).map(str.encode),
    ),
    st.booleans(),
)
def test_fuzz_fau(data, named):
    au_names = ("Jaw drop", "Lip stretcher", "Other") if named else None
    anim = _rejects_cleanly(read_animation, _file("a.fau", data), (), au_names, None, None, name="a.fau")
    if anim is not None:
        assert anim.n_frames > 0 and _finite(anim.times, anim.weights) and np.all(np.diff(anim.times) >= 0)
        assert anim.weights.shape[0] == anim.n_frames


LLF_HEADER = ["Timecode", "BlendShapeCount", *(n[0].upper() + n[1:] for n in ARKIT_NAMES), *LLF_ROTATIONS]
LLF_SEED = (",".join(LLF_HEADER) + "\r\n"  # as the iPhone app writes a take: 63 fields, count 61, CRLF
            + "".join(f"14:03:59:{f:02d}.207,61," + ",".join(f"{0.01 * ((f + k) % 90):.4f}" for k in range(61)) + "\r\n"
                      for f in (57, 58, 59))).encode()
LLF_SMALL_SEED = (
    b"Timecode,BlendShapeCount,JawOpen,MouthClose,HeadYaw\n00:00:00:00.000,3,0.10,0.00,0.02\n00:00:00:01.000,3,0.25,0.05,0.02\n"
)


def _check_animation(anim, names: tuple[str, ...]) -> None:
    """The documented ranges of a blendshape animation (docs/formats.md, io/checks.py)."""
    n = anim.n_frames
    assert n > 0 and anim.times.shape == (n,) and anim.weights.shape == (n, len(names) or len(ARKIT_NAMES))
    assert _finite(anim.times, anim.weights) and np.all(np.diff(anim.times) >= 0)
    assert abs(anim.times[0]) <= MAX_TIME_S and anim.times[-1] - anim.times[0] <= MAX_TIME_S
    assert np.abs(anim.weights).max(initial=0) <= MAX_WEIGHT


def _read_text_then(parse, name: str, data: bytes, *args):
    """``parse(text, path, *args)`` on the file's text as the animation reader decodes it."""
    path = _file(name, data)
    text = _rejects_cleanly(read_text, path, "animation file", name=name)
    return None if text is None else _rejects_cleanly(parse, text, path, *args, name=name)


@pytest.mark.slow
@FUZZ
@given(
    st.one_of(
        _mutated(LLF_SEED),
        _mutated(LLF_SMALL_SEED),
        *(_renumbered(seed.decode()).map(str.encode) for seed in (LLF_SEED, LLF_SMALL_SEED)),
        _text_from(
            "0123456789:.,-\n", ("Timecode,BlendShapeCount,", "JawOpen", "jawopen", "HeadYaw", ",61,", "23:59:59:59.")
        ).map(str.encode),
    ),
    st.sampled_from([NAMES, ()]),
    st.sampled_from([60.0, 30.0, 23.976]),
)
def test_fuzz_live_link_face(data, names, fps):
    anim = _read_text_then(parse_live_link_csv, "take.csv", data, names, fps)
    _outcome(anim)
    if anim is not None:
        _check_animation(anim, names)
        assert anim.times[0] == 0  # measured from the first row's timecode


ARKIT_CSV_SEED = (
    "time,"
    + ",".join(ARKIT_NAMES)
    + "\n"
    + "".join(
        f"{t!r}," + ",".join(f"{0.02 * ((k + i) % 50):.3f}" for i in range(52)) + "\n"
        for k, t in enumerate((0.0, 1 / 30, 2 / 30))
    )
).encode()
MEDIAPIPE_SEED = (
    b"frame,_neutral,jawOpen,mouthSmileLeft,MouthClose\n0,0.91,0.10,0.00,0\n1,0.84,0.21,0.05,0.1\n2,0.8,0.3,0.1,0.2\n"
)


@pytest.mark.slow
@FUZZ
@given(
    st.one_of(
        _mutated(ARKIT_CSV_SEED),
        _mutated(MEDIAPIPE_SEED),
        *(_renumbered(seed.decode()).map(str.encode) for seed in (ARKIT_CSV_SEED, MEDIAPIPE_SEED)),
        _text_from('0123456789.,-\n"e', ("time,", "frame,", "jawOpen", "JAWOPEN", "_neutral", "mouthClose")).map(str.encode),
    ),
    st.sampled_from([NAMES, ()]),
    st.sampled_from([None, 30.0]),
)
def test_fuzz_arkit_csv(data, names, fps):
    anim = _read_text_then(parse_arkit_csv, "mp.csv", data, names, fps)
    _outcome(anim)
    if anim is not None:
        _check_animation(anim, names)


TEXTGRID_TIERS = (1.6, [("IntervalTier", "sílabas", [Label(0, 0.1, ""), Label(0.1, 0.5, "pa"), Label(0.5, 1.6, 'mí "x"')]),
                        ("TextTier", "bell", [Label(0.5, 0.5, "ding")]),
                        ("IntervalTier", "words", [Label(0, 1.6, "pa mí")])])
TEXTGRID_LONG = textgrid_text(TEXTGRID_TIERS[1], TEXTGRID_TIERS[0])
TEXTGRID_SHORT = textgrid_text(TEXTGRID_TIERS[1], TEXTGRID_TIERS[0], short=True)
TEXTGRID_ENCODINGS = {"utf-8": b"", "utf-8-sig": b"", "utf-16-be": codecs.BOM_UTF16_BE, "utf-16-le": codecs.BOM_UTF16_LE}


def _praat_bytes(text: str, encoding: str) -> bytes:
    return TEXTGRID_ENCODINGS[encoding] + text.encode(encoding)


def _check_tiers(tiers, path: Path) -> None:
    assert tiers and all(t.kind in ("IntervalTier", "TextTier") and isinstance(t.name, str) for t in tiers)
    for tier in tiers:
        assert tier.kind == "IntervalTier" or not tier.labels
        assert all(
            np.isfinite([label.start, label.end]).all() and label.start <= label.end and label.text == label.text.strip() != ""
            for label in tier.labels
        )
    labels = _rejects_cleanly(tier_labels, tiers, path, name=path.name)
    assert labels is None or labels


@pytest.mark.slow
@FUZZ
@given(
    st.one_of(
        *(
            _mutated(_praat_bytes(text, encoding))
            for text in (TEXTGRID_LONG, TEXTGRID_SHORT)
            for encoding in ("utf-8", "utf-16-be")
        ),
        _mutated(_praat_bytes(TEXTGRID_SHORT, "utf-16-le")),
        *(
            st.tuples(_renumbered(text), st.sampled_from(sorted(TEXTGRID_ENCODINGS))).map(lambda t: _praat_bytes(*t))
            for text in (TEXTGRID_LONG, TEXTGRID_SHORT)
        ),
        _text_from(
            '0123456789. \n"=[]:-',
            (
                'File type = "ooTextFile"\nObject class = "TextGrid"\n',
                '"IntervalTier"',
                '"TextTier"',
                "xmin = ",
                "xmax = ",
                "size = ",
                "intervals: size = ",
                "text = ",
                "item [1]:",
                "<exists>",
                "inf",
            ),
        ).map(str.encode),
    )
)
def test_fuzz_textgrid(data):
    path = _file("t.TextGrid", data)
    tiers = _rejects_cleanly(read_textgrid, path, name="t.TextGrid")
    _outcome(tiers)
    if tiers is not None:
        _check_tiers(tiers, path)


LABEL_CSV_SEED = 'start,end,label\n0.24,0.72,pa\n0.96,1.44,mí\n1.5,1.5,"a, ""b"""\n'.encode()


@pytest.mark.slow
@FUZZ
@given(st.one_of(_mutated(LABEL_CSV_SEED), _mutated(LABEL_CSV_SEED[16:]), _renumbered(LABEL_CSV_SEED.decode()).map(str.encode),
                 _text_from('0123456789.,\n -"pa\\e', ("start,end,label\n",)).map(str.encode)))
def test_fuzz_label_csv(data):
    labels = _rejects_cleanly(read_labels, _file("l.csv", data), name="l.csv")
    _outcome(labels)
    if labels is not None:
        assert labels and all(np.isfinite([label.start, label.end]).all() and 0 <= label.start <= label.end
                              and label.text == label.text.strip() != "" for label in labels)


# -- binary readers ---------------------------------------------------------------------------------
def _npz(**arrays) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


ANY_ARRAY: st.SearchStrategy[np.ndarray] = st.one_of(
    hnp.arrays(st.sampled_from([np.float64, np.float32, np.int64, np.int16, np.uint8, np.bool_, np.complex64]),
               hnp.array_shapes(min_dims=0, max_dims=4, max_side=5)),
    hnp.arrays(hnp.unicode_string_dtypes(max_len=4), hnp.array_shapes(min_dims=0, max_dims=2, max_side=4)),
    hnp.arrays(np.float64, st.tuples(st.integers(0, 4), st.integers(0, 6), st.just(3)),
               elements=st.floats(allow_nan=True, allow_infinity=True, width=64)),
    hnp.arrays(np.float64, st.tuples(st.integers(1, 4), st.just(5), st.just(3)), elements=st.floats(-10, 10)),
    st.just(np.zeros(3, dtype=[("x", float)])),
)
ANIMATION_KEYS = st.sampled_from(["positions", "displacements", "times", "fps", "other"])
ANIMATION_SEED = _npz(positions=np.zeros((3, 5, 3)), times=np.array([0, 0.04, 0.08]), fps=np.array(25.0))


@pytest.mark.slow
@FUZZ
@given(st.one_of(st.dictionaries(ANIMATION_KEYS, ANY_ARRAY, max_size=4).map(lambda d: _npz(**d)), _mutated(ANIMATION_SEED)),
       st.sampled_from([None, 5]))
def test_fuzz_npz_animation(data, n_control):
    anim = _rejects_cleanly(read_npz_animation, _file("a.npz", data), n_control, name="a.npz")
    if anim is not None:
        assert anim.positions.ndim == 3 and anim.positions.shape[2] == 3 and len(anim.times) == len(anim.positions)
        assert _finite(anim.positions, anim.times) and np.all(np.diff(anim.times) >= 0)
        assert n_control is None or anim.positions.shape[1] == n_control


BLENDSHAPE_SEED = _npz(names=np.array(["jawOpen", "mouthClose"]), unit=np.array([0, 1, 1], np.int16),
                       vertex=np.array([0, 1, 2], np.int32), delta=np.ones((3, 3), np.float32), n_vertices=np.array(4))
BLENDSHAPE_ARRAYS = st.fixed_dictionaries(
    {},
    optional={"names": st.one_of(ANY_ARRAY, st.just(np.array(["jawOpen", "mouthClose"]))),
              "unit": st.one_of(ANY_ARRAY, hnp.arrays(np.int64, 3, elements=st.integers(-2, 3))),
              "vertex": st.one_of(ANY_ARRAY, hnp.arrays(np.int64, 3, elements=st.integers(-2, 5))),
              "delta": st.one_of(ANY_ARRAY, hnp.arrays(np.float64, (3, 3))),
              "n_vertices": st.one_of(ANY_ARRAY, st.integers(-3, 6).map(np.array))},
)


@pytest.mark.slow
@FUZZ
@given(st.one_of(BLENDSHAPE_ARRAYS.map(lambda d: _npz(**d)), _mutated(BLENDSHAPE_SEED)))
def test_fuzz_blendshape_npz(data):
    shapes = _rejects_cleanly(load_blendshapes, _file("b.npz", data), 4, name="b.npz")
    if shapes is not None:
        assert shapes.matrix.shape == (len(shapes.names), 12) and _finite(shapes.matrix.data)


# -- meshes and sidecars ----------------------------------------------------------------------------
OBJ_SEED = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0.5\nvn 0 0 1\nf 1 2 3\nf 2 4 3\nf 1//1 2//1 4//1\n"
PLY_SEED = (b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 2\n"
            b"property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1 1 1\n3 0 1 2\n3 1 3 2\n")


@pytest.mark.slow
@FUZZ
@given(st.one_of(_mutated(OBJ_SEED).map(lambda b: ("m.obj", b)), _mutated(PLY_SEED).map(lambda b: ("m.ply", b)),
                 _text_from("vf 0123456789.-/\n", ("v ", "f ", "1e78", "vt ")).map(lambda t: ("m.obj", t.encode()))))
def test_fuzz_mesh(case):
    name, data = case
    out = _rejects_cleanly(load_mesh_arrays, _file(name, data), name=name)
    if out is not None:
        vertices, faces = out
        assert vertices.shape[1] == 3 and _finite(vertices) and np.abs(vertices).max() <= MAX_COORDINATE
        assert faces.shape[1] == 3 and len(faces) >= 1 and faces.min() >= 0 and faces.max() < len(vertices)


JSON_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-10, 10), st.integers(), st.floats(), st.text(max_size=5)),
    lambda inner: st.one_of(st.lists(inner, max_size=5), st.dictionaries(st.sampled_from(
        ["nape", "groups", "units", "lip", "lip_vertices", "head_vertex", "names", "region"]), inner, max_size=4)),
    max_leaves=12,
)


@pytest.mark.slow
@FUZZ
@given(
    st.one_of(
        JSON_VALUES.map(lambda v: json.dumps(v).encode()), _mutated(b'{"nape": [0, 1], "units": "mm", "groups": {"lip": [2]}}')
    )
)
def test_fuzz_sidecars(data):
    path = _file("side.json", data)
    meta = _rejects_cleanly(read_json_object, path, "sidecar", name="side.json")
    if meta is None:
        return
    head = _rejects_cleanly(validate_head_sidecar, meta, path, 4, name="side.json")
    if head is not None:
        nape, units, groups = head
        assert all(0 <= i < 4 for i in nape) and isinstance(units, str)
        assert all(g.size == 0 or (g.min() >= 0 and g.max() < 4) for g in groups.values())
    control = _rejects_cleanly(validate_control_sidecar, meta, path, 3, name="side.json")
    if control is not None and "lip_vertices" in control:
        assert all(0 <= i < 3 for i in control["lip_vertices"])


# -- round trips (readers with a writer) ------------------------------------------------------------
FINITE = st.floats(-1e4, 1e4, allow_nan=False)


@ROUND_TRIP
@given(
    st.lists(
        st.tuples(
            st.floats(0, 1e4),
            st.floats(0, 100),
            st.text(st.characters(blacklist_categories=("Cc", "Cs", "Zl", "Zp")), min_size=1, max_size=8).filter(str.strip),
        ),
        min_size=1,
        max_size=10,
    )
)
def test_labels_round_trip(items):
    labels = [Label(round(s, 6), round(s + d, 6), t.strip()) for s, d, t in items]
    back = parse_labels(audacity_track(labels), "l.txt")
    assert len(back) == len(labels)
    assert all(
        abs(a.start - b.start) < 1e-6 and abs(a.end - b.end) < 1e-6 and a.text == b.text
        for a, b in zip(back, labels, strict=True)
    )


LABEL_TEXT = st.text(st.characters(blacklist_categories=("Cc", "Cs", "Zl", "Zp")), min_size=1, max_size=8).filter(
    lambda t: t == t.strip() != ""
)


@ROUND_TRIP
@given(st.lists(st.tuples(st.floats(0, 1e4), st.floats(0, 100), LABEL_TEXT), min_size=1, max_size=10), st.booleans())
def test_label_csv_round_trip(items, header):
    """Labels written by Python's csv module (quoting as spreadsheets do) read back exactly."""
    labels = [Label(s, s + d, t) for s, d, t in items]
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    if header:
        writer.writerow(["start", "end", "label"])
    writer.writerows([label.start, label.end, label.text] for label in labels)
    assert read_labels(_file("round.csv", buffer.getvalue().encode())) == labels


@st.composite
def textgrids(draw):
    """(xmax, tiers) as ``textgrid_text`` writes them: interval tiers covering 0..xmax, point tiers inside it."""
    steps = draw(
        st.lists(
            st.tuples(st.floats(1e-3, 100), st.one_of(LABEL_TEXT, st.sampled_from(["", " ", '"', 'a "b" c']))),
            min_size=1,
            max_size=6,
        )
    )
    intervals, t = [], 0.0
    for duration, text in steps:
        intervals.append(Label(t, t + duration, text))
        t += duration
    xmax = t
    tiers = [("IntervalTier", draw(LABEL_TEXT), intervals)]
    for _ in range(draw(st.integers(0, 2))):
        if draw(st.booleans()):
            cuts = sorted(set(draw(st.lists(st.floats(1e-3, xmax - 1e-3), max_size=4)) if xmax > 2e-3 else []))
            bounds = [0.0, *cuts, xmax]
            tiers.append(
                (
                    "IntervalTier",
                    draw(LABEL_TEXT),
                    [Label(a, b, draw(LABEL_TEXT)) for a, b in itertools.pairwise(bounds) if a < b],
                )
            )
        else:
            points = sorted(draw(st.lists(st.floats(0, xmax), max_size=3)))
            tiers.append(("TextTier", draw(LABEL_TEXT), [Label(p, p, draw(LABEL_TEXT)) for p in points]))
    return xmax, tiers


@ROUND_TRIP
@given(textgrids(), st.booleans(), st.sampled_from(sorted(TEXTGRID_ENCODINGS)))
def test_textgrid_round_trip(grid, short, encoding):
    """A TextGrid in Praat's long or short text format, in each encoding Praat writes, reads back
    as its tiers: every non-blank interval a label, with its exact times."""
    xmax, tiers = grid
    back = read_textgrid(_file("round.TextGrid", _praat_bytes(textgrid_text(tiers, xmax, short), encoding)))
    assert [(t.kind, t.name) for t in back] == [(kind, name) for kind, name, _ in tiers]
    for tier, (kind, _, items) in zip(back, tiers, strict=True):
        expected = (
            [Label(item.start, item.end, item.text.strip()) for item in items if item.text.strip()]
            if kind == "IntervalTier"
            else []
        )
        assert list(tier.labels) == expected


@ROUND_TRIP
@given(st.floats(1e-6, 1e6), st.floats(-np.pi, np.pi), hnp.arrays(np.float64, 3, elements=FINITE),
       hnp.arrays(np.float64, st.integers(0, 5), elements=st.floats(-1e3, 1e3)), st.one_of(st.none(), st.floats(0, 100)))
def test_registration_round_trip(scale, angle, translation, shape, rms):
    c, s = np.cos(angle), np.sin(angle)
    rotation = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    back = parse_registration(format_registration(SavedRegistration(scale, rotation, translation, shape, rms)), "r.txt")
    np.testing.assert_allclose(back.rotation, rotation, atol=1e-11)
    np.testing.assert_allclose(back.translation, translation, rtol=1e-11, atol=1e-8)
    assert back.scale == pytest.approx(scale, rel=1e-11) and len(back.shape_parameters) == len(shape)


@st.composite
def wireframes(draw):
    n = draw(st.integers(3, 8))
    vertices = draw(hnp.arrays(np.float64, (n, 3), elements=FINITE))
    faces = draw(hnp.arrays(np.int64, (draw(st.integers(0, 6)), 3), elements=st.integers(0, n - 1)))
    units = tuple(Unit(f"unit {i}", np.array(draw(st.lists(st.integers(0, n - 1), max_size=3)), int),
                       np.zeros((0, 3))) for i in range(draw(st.integers(0, 2))))
    units = tuple(Unit(u.name, u.vertices, draw(hnp.arrays(np.float64, (len(u.vertices), 3), elements=FINITE))) for u in units)
    return Wireframe(vertices, faces, animation_units=units, animation_parameters=np.zeros(len(units)) if units else None)


@ROUND_TRIP
@given(wireframes())
def test_wfm_round_trip(wire):
    back = parse_wfm(format_wfm(wire), "c.wfm")
    np.testing.assert_allclose(back.vertices, wire.vertices, rtol=1e-9, atol=1e-9)  # the writer keeps 10 significant digits
    np.testing.assert_array_equal(back.faces, wire.faces)
    assert [u.name for u in back.animation_units] == [u.name for u in wire.animation_units]
    for a, b in zip(back.animation_units, wire.animation_units, strict=True):
        np.testing.assert_array_equal(a.vertices, b.vertices)
        np.testing.assert_allclose(a.deltas, b.deltas, rtol=1e-9, atol=1e-9)  # the writer keeps 10 significant digits


@ROUND_TRIP
@given(
    st.lists(st.tuples(st.text("abcdefghijklmnopqrstuvwxyz", min_size=1, max_size=4), st.floats(0, 1e6)), min_size=1, max_size=10)
)
def test_syllables_csv_round_trip(items):
    from faceinspect.reports.exports import cpp_stream_number, format_csv

    rows = [{"syllable": s, "n_frames": 3, "mean_roughness": v} for s, v in items]
    path = _file("syllables.csv", format_csv(rows).encode())
    names, values = read_syllable_roughness(path)
    assert names == [s for s, _ in items] and values == [float(cpp_stream_number(v)) for _, v in items]


@settings(max_examples=60, deadline=None, database=None)
@given(hnp.arrays(np.float64, (5, 3), elements=st.floats(-1e3, 1e3)), st.sampled_from([".obj", ".ply", ".off"]))
def test_mesh_round_trip(vertices, suffix):
    from faceinspect.reports.meshes import export_mesh

    faces = np.array([[0, 1, 2], [1, 3, 2], [2, 3, 4]])
    path = export_mesh(vertices, faces, _FOLDER / f"m{suffix}")
    back_vertices, back_faces = load_mesh_arrays(path)
    np.testing.assert_array_equal(back_faces, faces)
    np.testing.assert_allclose(back_vertices, vertices, rtol=1e-5, atol=1e-4)


def test_head_sidecar_round_trip(tmp_path):
    from faceinspect.reports.meshes import export_mesh

    export_mesh(np.eye(4, 3) + 1, np.array([[0, 1, 2], [0, 2, 3]]), tmp_path / "h.obj")
    (tmp_path / "h.json").write_text(json.dumps({"nape": [3], "units": "m", "groups": {"lip_upper": [0, 1]}}))
    head = load_head(tmp_path / "h.obj")
    assert head.nape.tolist() == [False, False, False, True] and head.units == "m" and head.groups["lip_upper"].tolist() == [0, 1]


def test_fau_and_npz_readers_agree_with_their_inputs(tmp_path):
    times = np.array([0.0, 0.5, 1.25])
    np.savez(tmp_path / "a.npz", displacements=np.arange(27.0).reshape(3, 3, 3), times=times)
    anim = read_npz_animation(tmp_path / "a.npz", 3)
    assert anim.positions is not None
    assert anim.displacements and np.array_equal(anim.times, times) and anim.positions[2, 2, 2] == 26
    text = "".join(f"{t:g} {w:g}\n" for t, w in zip(times, [0.1, 0.2, 0.3], strict=True))
    fau = parse_fau(text, "a.fau")
    assert fau.weights is not None
    np.testing.assert_allclose(fau.weights[:, 0], [0.1, 0.2, 0.3])


# -- GLB heads and landmark files (issue 27): mutations as an outside campaign makes them ---------
# At least 2,000 each (FACEINSPECT_FUZZ_EXAMPLES may lower it while developing).
CAMPAIGN = settings(FUZZ, max_examples=min(FUZZ_EXAMPLES, 2000))


@pytest.fixture(scope="module")
def glb_seeds(tmp_path_factory) -> dict[str, bytes]:
    """The small test head, and two real VRMs (0.x and 1.0, as the VRM Blender add-on writes them)."""
    from test_gltf_checks import small_head

    folder = tmp_path_factory.mktemp("glb-seeds")
    data = Path(__file__).parent / "data"
    return {"head.glb": small_head(folder / "head.glb").read_bytes(),
            "vrm0.vrm": (data / "modifier_shapekey_vrm0.vrm").read_bytes(),
            "vrm1.vrm": (data / "modifier_shapekey_vrm1.vrm").read_bytes()}


@pytest.mark.slow
@CAMPAIGN
@given(st.sampled_from(["head.glb", "vrm0.vrm", "vrm1.vrm"]), st.randoms(use_true_random=False))
def test_fuzz_glb(glb_seeds, name, rng):
    from mutations import mutate_glb

    head = _rejects_cleanly(load_head, _file(name, mutate_glb(glb_seeds[name], rng)), name=name)
    _outcome(head)
    if head is not None:
        assert _finite(head.vertices) and np.abs(head.vertices).max() <= MAX_COORDINATE
        if head.shapes is not None:
            assert _finite(head.shapes.matrix.data)


@pytest.fixture(scope="module")
def default_head_and_marks():
    from faceinspect import paths
    from faceinspect.engine.masks import head_landmarks, landmarks_json

    head = load_head(paths.DEFAULT_HEAD)
    shapes = load_blendshapes(paths.DEFAULT_BLENDSHAPES, head.n_vertices)
    return head, shapes, landmarks_json(head, head_landmarks(head, shapes, None))


@pytest.mark.slow
@CAMPAIGN
@given(st.randoms(use_true_random=False))
def test_fuzz_landmarks_json(default_head_and_marks, rng):
    from mutations import mutate_json_text

    from faceinspect.engine.masks import head_landmarks

    head, shapes, seed = default_head_and_marks
    path = _file("marks.json", mutate_json_text(seed, rng).encode("utf-8", "surrogatepass"))
    marks = _rejects_cleanly(head_landmarks, head, shapes, None, path, name="marks.json")
    _outcome(marks)
    if marks is not None:
        assert all(0 <= v < head.n_vertices for v in marks.named().values())
