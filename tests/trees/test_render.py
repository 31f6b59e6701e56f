"""Rendering the mission tree: text formats, Graphviz images, and a missing `dot`."""

from __future__ import annotations

import shutil

import pytest

from trees.exploration import create_exploration_tree
from trees.render import RenderError, render_image, render_text


@pytest.mark.parametrize("fmt", ["unicode", "ascii", "dot"])
def test_text_formats_name_the_leaves(fmt: str) -> None:
    text = render_text(create_exploration_tree(), fmt)
    assert "Select frontier" in text and "Capture 8 views" in text


def test_png_and_svg_are_images() -> None:  # scripts/setup.sh installs Graphviz
    root = create_exploration_tree()
    assert render_image(root, "png").startswith(b"\x89PNG")
    assert b"<svg" in render_image(root, "svg")


def test_missing_dot_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(RenderError, match="needs Graphviz's 'dot'"):
        render_image(create_exploration_tree(), "png")
