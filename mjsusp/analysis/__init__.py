"""What a run's trace says: indices and metrics, and the validation of the MuJoCo truck against the linear
model (``mjsusp validate``).

Imports :mod:`mjsusp.sim` and the layers below it.
"""
