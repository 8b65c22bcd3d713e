import os

# The one place tests pick the GL backend: before any test module imports mujoco, which fixes its
# backend at import, headless EGL.
os.environ.setdefault("MUJOCO_GL", "egl")

from hypothesis import settings

# CI runs the same examples every time (a failure there must reproduce); local runs explore anew.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
