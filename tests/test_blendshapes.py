"""Blendshape sets (faceinspect/io/blendshapes.py): the embedded head's are ARKit's 52 units."""

from __future__ import annotations

from helpers import HEAD_NAMES


def test_blendshapes_are_the_52_arkit_units():
    assert len(HEAD_NAMES) == 52 and "jawOpen" in HEAD_NAMES and "mouthPucker" in HEAD_NAMES
