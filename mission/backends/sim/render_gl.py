"""Choose MuJoCo's off-screen GL backend before mujoco is imported, and import it.

MuJoCo reads `MUJOCO_GL` once, when it is first imported, so every simulator module gets
mujoco through `import_mujoco()`. Unset → EGL (Mesa's software renderer on a machine with
no GPU), with OSMesa as the fallback when an EGL context cannot start; an explicit value is
honoured as given. An EGL renderer must be used from the thread that created it.

Mesa's software rasteriser (llvmpipe) splits each frame among one thread per core by default.
For this simulator's small frames (160×120 sensing, 320×240 views) handing the tiles out costs
more than it saves, and those threads take the core that the room segmentation and the
classifier run on, so `LP_NUM_THREADS` defaults to 0 (rasterise in the drawing thread); a value
already set is honoured. The frames are bit-identical either way (`python -m bench.sim` times
both).
"""

from __future__ import annotations

import os
import subprocess
import sys
from types import ModuleType

from mission.backends.sim.errors import RenderError

GL_BACKENDS: tuple[str, ...] = ("egl", "osmesa")
"""Values of MUJOCO_GL that render off-screen without a display."""

RASTERISER_THREADS = "LP_NUM_THREADS"
"""Mesa's variable for llvmpipe's rasteriser threads, read once when a GL context first starts."""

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
    """The GL backend MuJoCo will use; sets `MUJOCO_GL` when it was unset, and
    `LP_NUM_THREADS` to 0 when it was unset (module docstring).

    Raises RenderError naming the value when MUJOCO_GL is set to something that cannot
    render off-screen, or when it is unset and neither EGL nor OSMesa can start.
    """
    if "mujoco" in sys.modules:
        return _imported_backend()
    os.environ.setdefault(RASTERISER_THREADS, "0")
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
