"""The workflow layer: MLflow tracking (:mod:`.tracking`) and the study report (:mod:`.report`).

Imports every layer below it; only the apps import it.
"""
