import os

from hypothesis import settings

# CI runs the same examples every time (a failure there must reproduce); local runs explore anew.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
