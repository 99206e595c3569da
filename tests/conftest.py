"""Test-wide settings: offscreen rendering, quiet numba, a fixed hypothesis profile."""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

# A shell without job control starts background jobs (`cmd &`, `nohup cmd &`)
# with SIGINT ignored, and an ignored signal stays ignored across exec: the
# CLIs the tests start would then never see the Ctrl-C the tests send them
# (tests/cli/test_interrupts.py). The tests are about evorob's handling of
# SIGINT, not the launching shell's, so the default handler comes back here;
# a caught signal is reset to the default in every child.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

# pytest runs in importlib mode (test files of different systems share
# basenames), so folders with shared helper modules (gp_helpers.py...) go on
# sys.path for their tests to import them.
for _folder in sorted({p.parent for p in Path(__file__).parent.rglob("*.py")}):
    if any(not f.name.startswith(("test_", "conftest", "__init__")) for f in _folder.glob("*.py")):
        sys.path.insert(0, str(_folder))

from hypothesis import HealthCheck, settings  # noqa: E402

settings.register_profile(
    "evorob",
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    derandomize=True,
)
settings.load_profile("evorob")
