"""The PI-ROM as an MLflow *model from code*: MLflow stores this file's source with the model and runs it on load.

Logging the model from a file, rather than a pickled Python object, means a registered model holds no opaque
pickle (cloudpickle would record the class by module path and run whatever a tampered artifact contains); what
loading executes is this short, readable file. The weights themselves are read by ``PIROM.load``: JSON and NumPy
arrays (``weights.npz``, read with ``allow_pickle=False``), checked against the digest in ``meta.json``.
"""

from mlflow.models import set_model

from aerorom.workflow.tracking.registry import PIROMPyfunc

set_model(PIROMPyfunc())
