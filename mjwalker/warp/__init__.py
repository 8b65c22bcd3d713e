"""Many bodies on MuJoCo Warp (``pip install "mjwalker[gpu]"``): :class:`WarpBatch`, a
:class:`mjwalker.physics.batch.WalkerBatch` whose physics steps on a GPU (or Warp's CPU device),
checked against the C engine (docs/warp.md). The C engine stays the default and the reference.

Importing this package needs neither ``mujoco_warp`` nor ``warp``: making a ``WarpBatch`` does,
and without them it says how to install them, in one line.
"""

from __future__ import annotations

from mjwalker.warp.batch import INSTALL, WarpBatch, available

__all__ = ["INSTALL", "WarpBatch", "available"]
