"""The versions of mjwalker and of the MuJoCo it steps, read from the installed packages with
nothing imported (so that ``mjwalker --version`` answers at once)."""

from __future__ import annotations

from importlib import metadata


def versions() -> dict[str, str]:
    """``{"mjwalker": ..., "mujoco": ...}``, as policy files record them."""
    import mjwalker

    return {"mjwalker": mjwalker.__version__, "mujoco": metadata.version("mujoco")}


def version_line() -> str:
    """``mjwalker --version``'s line: "mjwalker 0.3.0 (MuJoCo 3.3.0)"."""
    found = versions()
    return f"mjwalker {found['mjwalker']} (MuJoCo {found['mujoco']})"
