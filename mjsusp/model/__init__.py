"""What the truck and the world are: the vehicle and its loading, roads, the complex model's force laws and
record layout, the MJCF truck and scene.

Imports only :mod:`mjsusp.core` (docs/design.md, section 2).
"""
