"""The ways in: the ``mjsusp`` command, the dm_control task, off-screen rendering and its OpenGL set-up.

The top layer: it imports any layer below it; none imports it.
"""
