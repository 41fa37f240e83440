"""A spec as self-contained MJCF with every digit of the numbers the builder sets (:func:`to_xml`)."""

from __future__ import annotations

from xml.etree import ElementTree

import mujoco
import numpy as np


def to_xml(spec: mujoco.MjSpec) -> str:
    """Self-contained MJCF of ``spec``: includes resolved, the road's heightfield data inline (``elevation``).

    ``MjSpec.to_xml`` prints numbers with ``%g`` (6 significant digits), which would round masses, inertias,
    spring references, positions and the road's elevation data. So the number attributes of the named elements
    that the builder sets (positions, sizes, inertials, joint springs and dampers, actuator parameters,
    heightfield size and data) and of ``<option>`` and ``<statistic>`` are rewritten from the spec with all their
    digits (Python's shortest round-trip ``repr``): the XML re-loads into the same model. Orientations (the
    quaternions MuJoCo writes for ``xyaxes``/``zaxis``, light directions) keep ``%g``: they are visual, ~1e-7.
    The spec is compiled first (MjSpec writes XML only from a compiled spec).
    """
    spec.compile()
    root = ElementTree.fromstring(spec.to_xml())
    for element in root.iter():
        values = _exact_attribute_values(spec, element)
        for attribute, numbers in values.items():
            if attribute in element.attrib:
                count = len(element.attrib[attribute].split())
                element.set(attribute, _format_numbers(numbers[:count] if count < len(numbers) else numbers))
    ElementTree.indent(root, space="  ")
    return ElementTree.tostring(root, encoding="unicode") + "\n"


def _exact_attribute_values(spec: mujoco.MjSpec, element: ElementTree.Element) -> dict[str, np.ndarray]:
    """The spec's numbers behind ``element``'s attributes, by attribute name (empty when not known)."""
    tag, name = element.tag, element.get("name")
    if tag == "option":
        return {"timestep": _numbers(spec.option.timestep)}
    if tag == "statistic":
        return {"extent": _numbers(spec.stat.extent), "center": _numbers(spec.stat.center)}
    if tag == "inertial":
        return {}  # handled with its body
    finder = _SPEC_FINDERS.get(tag)
    item = finder(spec, name) if finder is not None and name else None
    if item is None:
        return {}
    values = {attribute: _numbers(getattr(item, field)) for attribute, field in _SPEC_FIELDS[tag].items()}
    if tag == "body":
        inertial = element.find("inertial")
        if inertial is not None:
            exact = {"mass": item.mass, "pos": item.ipos, "diaginertia": item.inertia}
            for attribute, value in exact.items():
                if attribute in inertial.attrib:
                    inertial.set(attribute, _format_numbers(_numbers(value)))
    if tag == "hfield":
        rows = np.asarray(item.userdata, dtype=float).reshape(item.nrow, item.ncol)
        values["elevation"] = rows[::-1].ravel()  # MJCF lists the top row first; the data are bottom-to-top
    return values


_SPEC_FINDERS = {
    "body": lambda spec, name: spec.body(name),
    "frame": lambda spec, name: spec.frame(name),
    "joint": lambda spec, name: spec.joint(name),
    "geom": lambda spec, name: spec.geom(name),
    "site": lambda spec, name: spec.site(name),
    "camera": lambda spec, name: spec.camera(name),
    "general": lambda spec, name: spec.actuator(name),
    "hfield": lambda spec, name: spec.hfield(name),
}
_SPEC_FIELDS = {
    "body": {"pos": "pos"},
    "frame": {"pos": "pos"},
    "joint": {"pos": "pos", "axis": "axis", "stiffness": "stiffness", "damping": "damping", "springref": "springref"},
    "geom": {"pos": "pos", "size": "size"},
    "site": {"pos": "pos", "size": "size"},
    "camera": {"pos": "pos", "quat": "quat"},
    "general": {"gear": "gear", "gainprm": "gainprm", "biasprm": "biasprm", "forcerange": "forcerange"},
    "hfield": {"size": "size"},
}


def _numbers(value: object) -> np.ndarray:
    return np.atleast_1d(np.asarray(value, dtype=float)).ravel()


def _format_numbers(numbers: np.ndarray) -> str:
    return " ".join(repr(float(number)) for number in numbers)
