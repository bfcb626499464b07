"""The ROM layer: physics baselines plus a residual network, and how good and fast they are.

- :mod:`.baseline`: thin-airfoil lift and drag-polar baselines (least squares);
- :mod:`.features`, :mod:`.network`, :mod:`.config`, :mod:`.train`: the residual network and its training (torch);
- :mod:`.forward`, :mod:`.pirom`, :mod:`.ensemble`: inference in NumPy (``PIROM.load(dir).predict(alpha_deg, camber,
  re)``), for one model or a seed ensemble;
- :mod:`.query`: the one input check and envelope, and the :class:`SectionModel` protocol;
- :mod:`.metrics`, :mod:`.evaluation`, :mod:`.neuralfoil`, :mod:`.speed`, :mod:`.plots`: accuracy and speed.

Imports the data layer (tables) and nothing above it. ``PIROM`` is imported on first use, so a light submodule
(``rom.config``: the schema an app validates before it loads anything) does not pull in inference or torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from aerorom.rom.pirom import PIROM

__all__ = ["PIROM"]


def __getattr__(name: str) -> Any:
    if name == "PIROM":
        from aerorom.rom.pirom import PIROM

        return PIROM
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
