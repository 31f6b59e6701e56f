"""Rendering a tree for debugging: text (unicode, ascii) or Graphviz (dot source, svg, png)."""

from __future__ import annotations

import shutil
import subprocess

import py_trees

FORMATS = ("unicode", "ascii", "dot", "svg", "png")


class RenderError(RuntimeError):
    """A tree could not be rendered in the asked format (the message says why)."""


def render_text(root: py_trees.behaviour.Behaviour, fmt: str, show_status: bool = False) -> str:
    """The tree as text: `unicode`, `ascii` or `dot` (Graphviz source)."""
    if fmt == "unicode":
        return py_trees.display.unicode_tree(root, show_status=show_status)
    if fmt == "ascii":
        return py_trees.display.ascii_tree(root, show_status=show_status)
    if fmt == "dot":
        return str(py_trees.display.dot_tree(root).to_string())
    raise RenderError(f"format {fmt!r} is not a text format; expected unicode, ascii or dot")


def render_image(root: py_trees.behaviour.Behaviour, fmt: str) -> bytes:
    """The tree as an `svg` or `png` image, drawn by Graphviz's `dot` (RenderError naming the
    missing program when it is not installed)."""
    if fmt not in ("svg", "png"):
        raise RenderError(f"format {fmt!r} is not an image format; expected svg or png")
    dot = shutil.which("dot")
    if dot is None:
        raise RenderError(
            f"rendering {fmt} needs Graphviz's 'dot' program (Debian: apt-get install graphviz)"
        )
    source = render_text(root, "dot").encode()
    done = subprocess.run([dot, f"-T{fmt}"], input=source, capture_output=True, check=False)
    if done.returncode != 0:
        raise RenderError(f"dot -T{fmt} failed: {done.stderr.decode(errors='replace').strip()}")
    return done.stdout
