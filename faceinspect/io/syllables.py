"""The built-in animation: the thesis' 27 syllables as ARKit blendshape weights (docs/heads.md, "The embedded default").

Each syllable is a consonant target then a vowel target, between rests. The key poses are laid
out on a 25 fps timeline and smoothed with a Gaussian (coarticulation: a pose starts before its
interval and lingers after it), so neighbouring visemes blend as in speech. Labels mark each
syllable from consonant onset to vowel release.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d

from faceinspect.io.animation import Animation
from faceinspect.io.labels import Label

# The thesis' order; each row is three consonants, each with a, i and u.
THESIS_SYLLABLES = (
    "pa", "pi", "pu", "ta", "ti", "tu", "ka", "ki", "ku",
    "ba", "bi", "bu", "ma", "mi", "mu", "fa", "fi", "fu",
    "sa", "si", "su", "ya", "yi", "yu", "da", "di", "du",
)
FPS = 25.0


def _both(name: str, value: float) -> dict[str, float]:
    return {f"{name}Left": value, f"{name}Right": value}


# Viseme targets as ARKit weights (0..1), from the articulation of each sound.
CONSONANTS: dict[str, dict[str, float]] = {
    # bilabial stops and nasal: lips pressed shut
    "p": {"mouthClose": 0.25, "jawOpen": 0.08, "mouthRollLower": 0.25, "mouthRollUpper": 0.2, **_both("mouthPress", 0.5)},
    "b": {"mouthClose": 0.2, "jawOpen": 0.08, "mouthRollLower": 0.2, "mouthRollUpper": 0.15, **_both("mouthPress", 0.35)},
    "m": {"mouthClose": 0.2, "jawOpen": 0.06, "mouthRollLower": 0.15, "mouthRollUpper": 0.1, **_both("mouthPress", 0.25)},
    # labiodental: lower lip tucked under the upper teeth
    "f": {"jawOpen": 0.1, "mouthRollLower": 0.6, "mouthShrugUpper": 0.2, **_both("mouthUpperUp", 0.25)},
    # alveolar and velar stops: jaw slightly open, lips relaxed
    "t": {"jawOpen": 0.16, "mouthShrugUpper": 0.1, **_both("mouthStretch", 0.1)},
    "d": {"jawOpen": 0.18, "mouthShrugUpper": 0.08, **_both("mouthStretch", 0.08)},
    "k": {"jawOpen": 0.22, **_both("mouthStretch", 0.12)},
    # sibilant: teeth close, lips spread
    "s": {"jawOpen": 0.05, **_both("mouthStretch", 0.3), **_both("mouthSmile", 0.15)},
    # palatal approximant: spread, nearly closed
    "y": {"jawOpen": 0.1, **_both("mouthSmile", 0.25), **_both("mouthStretch", 0.2)},
}
VOWELS: dict[str, dict[str, float]] = {
    "a": {"jawOpen": 0.55, **_both("mouthLowerDown", 0.25), **_both("mouthUpperUp", 0.1)},
    "i": {"jawOpen": 0.15, **_both("mouthSmile", 0.4), **_both("mouthStretch", 0.35)},
    "u": {"jawOpen": 0.12, "mouthPucker": 0.7, "mouthFunnel": 0.4},
}

# Frames of each phase at 25 fps.
REST, CONSONANT, VOWEL, LEAD_IN = 6, 4, 8, 6
SMOOTHING_FRAMES = 1.6


def _pose(target: dict[str, float], names: tuple[str, ...]) -> np.ndarray:
    lookup = {n.lower(): i for i, n in enumerate(names)}
    w = np.zeros(len(names))
    for name, value in target.items():
        w[lookup[name.lower()]] = value
    return w


def syllable_animation(names: tuple[str, ...], syllables: tuple[str, ...] = THESIS_SYLLABLES, fps: float = FPS) -> Animation:
    """Blendshape weights for ``syllables`` (each a consonant of ``CONSONANTS`` and a vowel of
    ``VOWELS``) over blendshapes ``names`` (the 52 ARKit names), with labels."""
    keys: list[np.ndarray] = [np.zeros(len(names))] * LEAD_IN
    labels = []
    for syllable in syllables:
        consonant, vowel = syllable[:-1], syllable[-1]
        if consonant not in CONSONANTS or vowel not in VOWELS:
            raise ValueError(f"no viseme for syllable {syllable!r}")
        start = len(keys)
        keys += [_pose(CONSONANTS[consonant], names)] * CONSONANT
        keys += [_pose(VOWELS[vowel], names)] * VOWEL
        labels.append(Label(start / fps, len(keys) / fps, syllable))
        keys += [np.zeros(len(names))] * REST
    weights = gaussian_filter1d(np.asarray(keys), SMOOTHING_FRAMES, axis=0, mode="nearest")
    times = np.arange(len(weights)) / fps
    return Animation("blendshapes", times, tuple(names), np.clip(weights, 0.0, 1.0), labels=labels, fps=fps)
