"""``needs_gl``: skip a test where no OpenGL backend renders offscreen (shared by the video tests)."""

import pytest

from pipesim.study.video import NoGLBackend, check_gl

try:
    check_gl()
    GL_REASON = ""
except NoGLBackend as exc:  # pragma: no cover - depends on the machine
    GL_REASON = f"no OpenGL backend for offscreen rendering here: {exc}"

needs_gl = pytest.mark.skipif(bool(GL_REASON), reason=GL_REASON or "GL available")
