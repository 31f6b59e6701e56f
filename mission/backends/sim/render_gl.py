"""Choose MuJoCo's off-screen GL backend before mujoco is imported, and import it.

MuJoCo reads `MUJOCO_GL` once, when it is first imported, so every simulator module gets
mujoco through `import_mujoco()`. Unset → EGL (Mesa's software renderer on a machine with
no GPU), with OSMesa as the fallback when an EGL context cannot start; an explicit value is
honoured as given. An EGL renderer must be used from the thread that created it.
"""

from __future__ import annotations

import os
import subprocess
import sys
from types import ModuleType

from mission.backends.sim.errors import RenderError

GL_BACKENDS: tuple[str, ...] = ("egl", "osmesa")
"""Values of MUJOCO_GL that render off-screen without a display."""

_PROBE = (
    "import os; os.environ['MUJOCO_GL'] = {backend!r}\n"
    "import mujoco\n"
    "ctx = mujoco.GLContext(8, 8); ctx.make_current(); ctx.free()\n"
)
_PROBE_TIMEOUT_S = 60.0


def _backend_starts(backend: str) -> bool:
    """True when a fresh interpreter can open a GL context with this backend.

    Probed in a subprocess because a failed attempt cannot be undone inside this one.
    """
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE.format(backend=backend)],
            capture_output=True,
            timeout=_PROBE_TIMEOUT_S,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return done.returncode == 0


def choose_gl_backend() -> str:
    """The GL backend MuJoCo will use; sets `MUJOCO_GL` when it was unset.

    Raises RenderError naming the value when MUJOCO_GL is set to something that cannot
    render off-screen, or when it is unset and neither EGL nor OSMesa can start.
    """
    if "mujoco" in sys.modules:
        return _imported_backend()
    value = os.environ.get("MUJOCO_GL")
    if value is not None:
        backend = value.strip().lower()
        if backend not in GL_BACKENDS:
            raise RenderError(
                f"MUJOCO_GL={value!r} cannot render off-screen; use one of {', '.join(GL_BACKENDS)}"
            )
        return backend
    for backend in GL_BACKENDS:
        if _backend_starts(backend):
            os.environ["MUJOCO_GL"] = backend
            return backend
    raise RenderError(
        "MUJOCO_GL is unset and neither egl nor osmesa can start "
        "(install libegl1 libgl1-mesa-dri libopengl0, or libosmesa6)"
    )


def _imported_backend() -> str:
    value = os.environ.get("MUJOCO_GL", "")
    backend = value.strip().lower()
    if backend not in GL_BACKENDS:
        raise RenderError(
            f"mujoco was imported with MUJOCO_GL={value!r}, which cannot render off-screen; "
            f"use one of {', '.join(GL_BACKENDS)}"
        )
    return backend


def import_mujoco() -> ModuleType:
    """The mujoco module, imported after `choose_gl_backend()`; RenderError on failure."""
    backend = choose_gl_backend()
    try:
        import mujoco
    except (ImportError, RuntimeError) as err:
        raise RenderError(f"mujoco could not load with MUJOCO_GL={backend!r}: {err}") from err
    return mujoco
