"""The control laws as the engine applies them: one module a law family (docs/design.md, "Adding a control
law").

Imports :mod:`mjsusp.design` and the layers below it.
"""
