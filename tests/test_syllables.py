"""The syllable animation (faceinspect/io/syllables.py): the thesis' 27 syllables in order at 25 fps,
with coarticulation."""

from __future__ import annotations

import numpy as np
from helpers import HEAD_NAMES

from faceinspect.io.labels import frame_ranges
from faceinspect.io.syllables import THESIS_SYLLABLES, syllable_animation


def test_syllable_generator_follows_the_thesis_order_at_25_fps():
    anim = syllable_animation(HEAD_NAMES)
    assert anim.labels is not None and anim.weights is not None
    assert [label.text for label in anim.labels] == list(THESIS_SYLLABLES) and len(THESIS_SYLLABLES) == 27
    assert anim.fps == 25 and np.allclose(np.diff(anim.times), 0.04)
    assert anim.weights.shape == (anim.n_frames, 52)
    assert anim.weights.min() >= 0 and anim.weights.max() <= 1
    jaw = anim.weights[:, HEAD_NAMES.index("jawOpen")]
    frames = [np.arange(lo, hi) for lo, hi in frame_ranges(anim.labels, anim.times)]
    # "pa" opens the jaw far more than "pi"; "pu" puckers; rests between syllables
    assert jaw[frames[0]].max() > 2 * jaw[frames[1]].max()
    assert anim.weights[frames[2], HEAD_NAMES.index("mouthPucker")].max() > 0.4
    assert anim.weights[0].sum() < 0.05
    # coarticulation: weights change smoothly (no jumps of more than 0.25 per frame)
    assert np.abs(np.diff(anim.weights, axis=0)).max() < 0.25
