"""The ``mjsusp`` command (:mod:`mjsusp.app.cli`)."""

from mjsusp.app.cli import build_parser, main, run  # noqa: F401
