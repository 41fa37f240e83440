"""The truck as a dm_control task: ``mjsusp.env.load(task_name, seed=None, **kwargs)`` (:mod:`mjsusp.app.env`)."""

from mjsusp.app.env import *  # noqa: F403
from mjsusp.app.env import __all__  # noqa: F401
