"""mjsusp: active suspension of a heavy truck in MuJoCo, LQR design from the linear model, energy analysis."""

from mjsusp.lqr import Gains, design_gains
from mjsusp.vehicle import LoadedTruck, Vehicle, load_vehicle

__version__ = "0.1.0"
__all__ = ["Gains", "LoadedTruck", "Vehicle", "design_gains", "load_vehicle", "__version__"]
