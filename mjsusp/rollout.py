"""The interface scripts use to run the truck: ``RunSpec``, ``simulate``, ``simulate_many``
(:mod:`mjsusp.sim.rollout`)."""

from mjsusp.sim.rollout import *  # noqa: F403
from mjsusp.sim.rollout import __all__  # noqa: F401
