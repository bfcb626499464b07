"""Import shim: MLflow models registered before the layout moved pickle their pyfunc class as
``aerorom.tracking.PIROMPyfunc``; this keeps them loadable. New code imports :mod:`aerorom.workflow.tracking`."""

from aerorom.workflow.tracking.registry import PIROMPyfunc

__all__ = ["PIROMPyfunc"]
