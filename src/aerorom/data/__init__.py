"""The data layer: XFOIL polars for NACA and coordinate-file sections (plain flaps too), cleaned and split.

- :mod:`.xfoil`: the real XFOIL binary driven headless (FPE shim in ``_native/``), one process per polar;
- :mod:`.polars`: the strict polar-file parser; :mod:`.naca`: NACA 4-digit codes;
- :mod:`.coordinates`: sections from Selig/Lednicer coordinate files or the UIUC database (flaps: :mod:`.xfoil`);
- :mod:`.spec`: dataset specs (``conf/dataset``) and the jobs they imply; :mod:`.generate`: running them;
- :mod:`.cleaning`, :mod:`.splits`, :mod:`.prepare`: raw polars -> ``{all,train,val,test}.csv``;
- :mod:`.tables`: the one reader of processed tables; :mod:`.plots`: the polar and flapped-section figures.

Imports nothing of aerorom but ``io`` and ``config``.
"""

from aerorom.data.tables import read_table

__all__ = ["read_table"]
