"""Exceptions raised by mjwalker.

Every message names the problem and how to fix it, in one line, so that the CLI can print it as is.
"""


class MjwalkerError(Exception):
    """Base class of every error mjwalker raises on purpose."""


class InvalidArgumentError(MjwalkerError, ValueError):
    """A value given to a function, an environment or the CLI is out of range or of a wrong type."""


class InvalidFileError(MjwalkerError, ValueError):
    """A user file (reward matrix, policy) is missing, unreadable or malformed."""


class ModelNotFoundError(MjwalkerError, FileNotFoundError):
    """The MJCF model files could not be found."""


class PhysicsError(MjwalkerError, RuntimeError):
    """The simulation went unstable: MuJoCo warnings, NaN/inf, or a body far outside its arena."""


class RenderError(MjwalkerError, RuntimeError):
    """No OpenGL context could be created for offscreen rendering."""


class DisplayError(MjwalkerError, RuntimeError):
    """No window can be opened for MuJoCo's interactive viewer (no display, or none reachable)."""


class OutputError(MjwalkerError, OSError):
    """An output (policy, video, picture) could not be written: no space, read-only, bad name..."""


class InvalidModelError(MjwalkerError, ValueError):
    """An MJCF file that MuJoCo cannot load, or a model that is not the walker."""


class ConcurrentUseError(MjwalkerError, RuntimeError):
    """One WalkerSim was used from two threads at once; give each thread its own."""
