"""kbtool.vision.disparity_range: CLI bounds over the knowledge's, over the defaults."""

from __future__ import annotations

import pytest

from kbtool.errors import KnowledgeError, UsageError
from kbtool.knowledge.knowledge_base import load_knowledge
from kbtool.vision.disparity_range import with_disparity_range
from kbtool.vision.recognition import RecognitionOptions


def test_defaults_knowledge_and_options(kitchen_kb, kitchen_copy):
    opts = RecognitionOptions(objects=["cup"])
    s = with_disparity_range(kitchen_kb, opts).features.stereo
    assert (s.d_min, s.d_max) == (0, 128)
    cup = kitchen_copy / "objects" / "cup.yaml"
    text = cup.read_text().replace(
        "recognition:\n", "recognition:\n  disparity: {min: 4, max: 200}\n", 1
    )
    assert text != cup.read_text()
    cup.write_text(text)
    kb = load_knowledge(kitchen_copy)
    s = with_disparity_range(kb, opts).features.stereo
    assert (s.d_min, s.d_max) == (4, 200)
    s = with_disparity_range(
        kb, RecognitionOptions(objects=["cup"], disparity=(None, 300))
    ).features.stereo
    assert (s.d_min, s.d_max) == (4, 300)
    with pytest.raises(UsageError):
        with_disparity_range(kb, RecognitionOptions(objects=["cup"], disparity=(300, 200)))


def test_knowledge_range_must_be_ordered(kitchen_copy):
    cup = kitchen_copy / "objects" / "cup.yaml"
    cup.write_text(
        cup.read_text().replace(
            "recognition:\n", "recognition:\n  disparity: {min: 90, max: 20}\n", 1
        )
    )
    with pytest.raises(KnowledgeError, match="below max"):
        load_knowledge(kitchen_copy)
