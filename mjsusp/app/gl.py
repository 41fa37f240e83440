"""The OpenGL backend of MuJoCo's off-screen renderer, chosen before mujoco is imported.

MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported (``egl``, ``osmesa`` or ``glfw``; PyOpenGL
reads ``PYOPENGL_PLATFORM`` at its first import the same way). :func:`choose_backend` sets it, unless the user
has: EGL where it works (the GPU on a GPU machine, Mesa's llvmpipe on a CPU), else OSMesa. It loads and probes
the libraries with :mod:`ctypes` only, so it imports neither mujoco nor PyOpenGL.

Debian/Ubuntu packages: EGL needs ``libegl1`` (the dispatcher; it pulls in Mesa's vendor library
``libegl-mesa0``), ``libgl1-mesa-dri`` (Mesa's drivers, llvmpipe among them; an NVIDIA driver brings its own EGL)
and ``libopengl0`` or ``libgl1`` (the GL that PyOpenGL loads); OSMesa needs ``libosmesa6``.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

from mjsusp.core.errors import InputError

BACKENDS = ("egl", "osmesa")
EGL_PACKAGES = "libegl1 libgl1-mesa-dri libopengl0"
OSMESA_PACKAGES = "libosmesa6"
INSTALL_HINT = f"install EGL (Debian: apt-get install {EGL_PACKAGES}) or OSMesa (apt-get install {OSMESA_PACKAGES})"
_HINTS = {
    "egl": f"install EGL (Debian: apt-get install {EGL_PACKAGES}), or OSMesa ({OSMESA_PACKAGES}) with MUJOCO_GL=osmesa",
    "osmesa": f"install OSMesa (Debian: apt-get install {OSMESA_PACKAGES}), or EGL ({EGL_PACKAGES}) with MUJOCO_GL=egl",
}
_EGL_PLATFORM_DEVICE_EXT = 0x313F


class GLBackendError(RuntimeError):
    """No OpenGL backend for off-screen rendering; the message names what to install."""


def choose_backend() -> str:
    """Set ``MUJOCO_GL`` for off-screen rendering unless it is set, and return the backend MuJoCo will use.

    Order: the user's ``MUJOCO_GL``; else the ``PYOPENGL_PLATFORM`` the user set (``egl`` or ``osmesa``); else
    ``egl`` if an EGL device initialises, else ``osmesa`` if libOSMesa loads. If neither works, ``MUJOCO_GL`` is
    left unset (dm_control, for one, fails to import with a backend named that cannot load) and this returns
    ``""``: a renderer then fails with :class:`GLBackendError`. Once mujoco is imported the choice is made: this
    returns it (``glfw`` when ``MUJOCO_GL`` was unset then).
    """
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    if "mujoco" in sys.modules:
        return requested or "glfw"
    if requested:
        return requested
    platform = os.environ.get("PYOPENGL_PLATFORM", "").strip().lower()
    choice = platform if platform in BACKENDS else next((name for name in BACKENDS if works(name)), "")
    if choice:
        os.environ["MUJOCO_GL"] = choice
    return choice


def choose_backend_for_dm_control() -> str:
    """Set ``MUJOCO_GL`` before dm_control is imported, so that it never tries GLFW on a headless machine.

    dm_control reads ``MUJOCO_GL`` when it is first imported and, where it is unset, tries GLFW first, which
    warns (``X11: The DISPLAY environment variable is missing``) on every machine without a screen. With a
    display (``DISPLAY`` or ``WAYLAND_DISPLAY`` set) or a ``MUJOCO_GL`` of the user's, nothing changes. Headless,
    the backend is :func:`choose_backend`'s, or ``disabled`` (no rendering; physics works) where none works.
    Returns the value dm_control will see ("" for its own choice).
    """
    if os.environ.get("MUJOCO_GL") or os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return os.environ.get("MUJOCO_GL", "")
    if "mujoco" in sys.modules:  # mujoco's choice is made; pick dm_control's without probing mujoco's again
        choice = next((name for name in BACKENDS if works(name)), "")
    else:
        choice = choose_backend()
    os.environ["MUJOCO_GL"] = choice or "disabled"
    return os.environ["MUJOCO_GL"]


def works(backend: str) -> bool:
    """Whether ``backend`` (``egl`` or ``osmesa``) can make a context here, probed through ctypes."""
    probes = {"egl": _egl_works, "osmesa": _osmesa_works}
    if backend not in probes:
        raise InputError(f"unknown OpenGL backend {backend!r} (known: {', '.join(BACKENDS)})")
    try:
        return probes[backend]()
    except (OSError, AttributeError):
        return False


def backend_error(backend: str, error: BaseException) -> GLBackendError:
    """The one-line error for a renderer that ``backend`` could not create."""
    reason = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    if not backend:
        return GLBackendError(
            f"no OpenGL backend for off-screen rendering (neither EGL nor OSMesa works here): {INSTALL_HINT}"
        )
    if backend not in BACKENDS:
        return GLBackendError(
            f"no off-screen OpenGL context with MUJOCO_GL={backend or 'unset'} ({reason}): set MUJOCO_GL=egl or "
            f"osmesa before mujoco is imported, and {INSTALL_HINT}"
        )
    return GLBackendError(
        f"no OpenGL backend for off-screen rendering (MUJOCO_GL={backend}: {reason}): {_HINTS[backend]}"
    )


def _egl_works() -> bool:
    """An EGL device display initialises (as mujoco.egl makes it: eglQueryDevicesEXT, eglGetPlatformDisplayEXT)."""
    if not any(ctypes.util.find_library(name) for name in ("OpenGL", "GL")):  # PyOpenGL's GL, as it looks it up
        return False
    egl = ctypes.CDLL("libEGL.so.1")
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    query_address = egl.eglGetProcAddress(b"eglQueryDevicesEXT")
    display_address = egl.eglGetProcAddress(b"eglGetPlatformDisplayEXT")
    if not query_address or not display_address:
        return False
    query_devices = ctypes.CFUNCTYPE(
        ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_void_p), ctypes.POINTER(ctypes.c_int)
    )(query_address)
    platform_display = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p)(
        display_address
    )
    count = ctypes.c_int(0)
    if not query_devices(0, None, ctypes.byref(count)) or count.value <= 0:
        return False
    devices = (ctypes.c_void_p * count.value)()
    if not query_devices(count.value, devices, ctypes.byref(count)):
        return False
    egl.eglInitialize.restype = ctypes.c_uint
    egl.eglInitialize.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    egl.eglTerminate.argtypes = [ctypes.c_void_p]
    for device in devices[: count.value]:
        display = platform_display(_EGL_PLATFORM_DEVICE_EXT, device, None)
        if display and egl.eglInitialize(display, None, None):
            egl.eglTerminate(display)
            return True
    return False


def _osmesa_works() -> bool:
    """libOSMesa loads (PyOpenGL finds it by this name)."""
    name = ctypes.util.find_library("OSMesa")
    if name is None:
        return False
    ctypes.CDLL(name)
    return True
