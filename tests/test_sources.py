"""Animation sources, labels, perceptual tables and registration files."""


import numpy as np
import pytest
from helpers import assert_a_prefix, audacity_track
from hypothesis import given, settings
from hypothesis import strategies as st

from faceinspect import paths
from faceinspect.errors import InputError
from faceinspect.io.animation import parse_fau, read_npz_animation
from faceinspect.io.animation_files import read_animation
from faceinspect.io.blendshapes import load_blendshapes
from faceinspect.io.labels import Label, frame_ranges, parse_labels
from faceinspect.io.livelinkface import parse_live_link_csv
from faceinspect.io.perceptual import read_perceptual
from faceinspect.io.registration import SavedRegistration, format_registration, parse_registration
from faceinspect.io.syllables import THESIS_SYLLABLES, syllable_animation

NAMES = load_blendshapes(paths.DEFAULT_BLENDSHAPES).names


def test_blendshapes_are_the_52_arkit_units():
    assert len(NAMES) == 52 and "jawOpen" in NAMES and "mouthPucker" in NAMES


def test_syllable_generator_follows_the_thesis_order_at_25_fps():
    anim = syllable_animation(NAMES)
    assert anim.labels is not None and anim.weights is not None
    assert [label.text for label in anim.labels] == list(THESIS_SYLLABLES) and len(THESIS_SYLLABLES) == 27
    assert anim.fps == 25 and np.allclose(np.diff(anim.times), 0.04)
    assert anim.weights.shape == (anim.n_frames, 52)
    assert anim.weights.min() >= 0 and anim.weights.max() <= 1
    jaw = anim.weights[:, NAMES.index("jawOpen")]
    frames = [np.arange(lo, hi) for lo, hi in frame_ranges(anim.labels, anim.times)]
    # "pa" opens the jaw far more than "pi"; "pu" puckers; rests between syllables
    assert jaw[frames[0]].max() > 2 * jaw[frames[1]].max()
    assert anim.weights[frames[2], NAMES.index("mouthPucker")].max() > 0.4
    assert anim.weights[0].sum() < 0.05
    # coarticulation: weights change smoothly (no jumps of more than 0.25 per frame)
    assert np.abs(np.diff(anim.weights, axis=0)).max() < 0.25


LLF = (
    "Timecode,BlendshapeCount,EyeBlinkLeft,JawOpen,MouthClose,HeadYaw\n"
    "10:00:00:00.000,52,0.1,0.5,0.0,0.01\n"
    "10:00:00:01.500,52,0.2,0.25,0.1,0.02\n"
)


def test_live_link_face_csv():
    anim = parse_live_link_csv(LLF, "take.csv", NAMES, fps=60.0)
    assert anim.kind == "blendshapes" and anim.n_frames == 2
    np.testing.assert_allclose(anim.times, [0, 1.5 / 60])
    assert anim.weights is not None
    assert anim.weights[0, NAMES.index("jawOpen")] == 0.5
    assert anim.weights[1, NAMES.index("eyeBlinkLeft")] == 0.2


@pytest.mark.parametrize(
    "text, line",
    [
        (LLF.replace("10:00:00:01.500", "ten"), 3),
        (LLF.replace(",0.25,", ",x,"), 3),
        (LLF.rsplit(",", 1)[0], 3),
        ("time,JawOpen\n", 1),
    ],
)
def test_live_link_face_errors(text, line):
    with pytest.raises(InputError) as info:
        parse_live_link_csv(text, "take.csv", NAMES)
    assert info.value.line == line


def test_fau_plain_and_named():
    anim = parse_fau("# t a0 a1\n0 0.1 0.2\n0.04 0.3 0.4\n", "v.fau", ("Jaw drop", "Lip stretcher", "Other"))
    assert anim.weights is not None
    assert anim.kind == "au" and anim.weights.shape == (2, 3)
    np.testing.assert_allclose(anim.weights[1], [0.3, 0.4, 0])
    named = parse_fau("time,Lip stretcher\n0,0.5\n", "v.csv", ("Jaw drop", "Lip stretcher"))
    assert named.weights is not None
    np.testing.assert_allclose(named.weights, [[0, 0.5]])
    with pytest.raises(InputError) as info:
        parse_fau("0 1 2\n0.04 1\n", "v.fau")
    assert info.value.line == 2
    with pytest.raises(InputError, match="unknown AU"):
        parse_fau("time,Smile\n0,1\n", "v.csv", ("Jaw drop",))



def test_npz_animation(tmp_path):
    path = tmp_path / "a.npz"
    np.savez(path, positions=np.zeros((4, 5, 3)), fps=50.0)
    anim = read_npz_animation(path, 5)
    assert anim.kind == "positions" and np.allclose(anim.times, np.arange(4) / 50)
    with pytest.raises(InputError, match="expected 7 control points"):
        read_npz_animation(path, 7)
    np.savez(tmp_path / "b.npz", other=np.zeros(3))
    with pytest.raises(InputError, match="positions"):
        read_animation(tmp_path / "b.npz")


def test_audacity_labels_round_trip_and_errors():
    labels = parse_labels("0.000000\t0.480000\tpa\n0.48\t0.96\tpi\n")
    assert labels == [Label(0, 0.48, "pa"), Label(0.48, 0.96, "pi")]
    assert parse_labels(audacity_track(labels)) == labels
    with pytest.raises(InputError) as info:
        parse_labels("0\t1\tpa\n2\t1\tpi\n", "l.txt")
    assert info.value.line == 2
    with pytest.raises(InputError):
        parse_labels("0\tpa\n", "l.txt")
    assert frame_ranges(labels, np.arange(25) * 0.04).tolist() == [[0, 12], [12, 24]]


def test_perceptual_table_is_the_thesis_appendix_c(tmp_path):
    table = read_perceptual(paths.PERCEPTUAL_TABLE)
    assert sorted(table.syllables) == sorted(THESIS_SYLLABLES)
    assert table.lookup("pa") == (66.67, 91.67)
    bad = tmp_path / "p.csv"
    bad.write_text("syllable,animation_recognition_pct,real_video_recognition_pct\npa,150,1\n")
    with pytest.raises(InputError) as info:
        read_perceptual(bad)
    assert info.value.line == 2


def test_registration_file_round_trip_and_validation():
    angle = 0.3
    r = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    text = format_registration(SavedRegistration(120.0, r, np.array([1.0, 2.0, 3.0]), np.array([0.1, -0.2]), 1.5))
    back = parse_registration(text, "r.txt", 2)
    np.testing.assert_allclose(back.rotation, r)
    assert back.scale == 120 and back.shape_parameters.tolist() == [0.1, -0.2] and back.rms == 1.5
    with pytest.raises(InputError) as info:
        parse_registration(text.replace("scale=120", "scale=-1"), "r.txt")
    assert info.value.line == 2
    with pytest.raises(InputError, match="rotation"):
        parse_registration(text.replace("rotation=", "rotation=2 "), "r.txt")
    with pytest.raises(InputError, match="shape_parameters"):
        parse_registration(text, "r.txt", 5)




@settings(max_examples=100, deadline=None)
@given(st.integers(min_value=0, max_value=len(LLF)))
def test_a_truncated_live_link_file_is_an_error_or_its_first_frames(cut):
    full = parse_live_link_csv(LLF, "take.csv", NAMES)
    try:
        parsed = parse_live_link_csv(LLF[:cut], "take.csv", NAMES)
    except InputError:
        return
    assert_a_prefix(parsed, full, None)  # the last column, HeadYaw, is not read

