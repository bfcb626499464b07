"""The data layer: XFOIL polars for NACA sections, cleaned and split.

- :mod:`.xfoil`: the real XFOIL binary driven headless (FPE shim in ``_native/``), one process per polar;
- :mod:`.polars`: the strict polar-file parser; :mod:`.naca`: NACA 4-digit codes;
- :mod:`.spec`: dataset specs (``conf/dataset``) and the jobs they imply; :mod:`.generate`: running them;
- :mod:`.cleaning`, :mod:`.splits`, :mod:`.prepare`: raw polars -> ``{all,train,val,test}.csv``;
- :mod:`.tables`: the one reader of processed tables; :mod:`.plots`: the polar figure.

Imports nothing of aerorom but ``io`` and ``config``.
"""

from aerorom.data.tables import read_table

__all__ = ["read_table"]
