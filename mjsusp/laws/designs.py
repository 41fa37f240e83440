"""Controller designs as data: one TOML file per design in ``controllers/``, or a user's own file.

A design file::

    approach = "half"              # "passive", "quarter", "half" or "skyhook" (semi-active, below)
    weights = "ride_quality"       # a weight-set name, or a table [weights] of one's own (below)
    design_cargo = 18000.0         # kg: the gains are designed for this cargo, applied to any
    variant = "physical"           # or "thesis"
    plant = "standard"             # or "driving": the truck as the complex model drives it (optional)
    integral = false               # true: integral action on both deflections (LQI), or [front, rear] weights
    schedule = false               # true: gains scheduled on the cargo the truck senses (design_cargo unused)
    schedule_cargos = [0.0, 4500.0, 9000.0, 13500.0, 18000.0]   # kg, the schedule's grid (optional)

    [force_limit]
    enabled = true
    max = 70000.0                  # N, |F| ≤ max (Appendix N's actuator code)

    [power_limit]
    enabled = true
    front = 29827.99               # W (40 hp, Table 7.1)
    rear = 55927.49                # W (75 hp, Table 7.1)

A weight table of one's own: ``[weights]`` with ``accelerations = [...]`` (1 for the quarter car: Z̈s; 2 for
the half car: Z̈cg, θ̈) and ``states = [...]`` (4 or 8, in the model's state order), and optionally
``integral_f`` and ``integral_r``, the weights of the integrated front and rear deflections (both or neither;
they turn integral action on).

``plant`` (:data:`mjsusp.design.linear.PLANTS`) is the plant the gains are designed on: ``standard``, the thesis's
models
(the default), or ``driving``, linearised about steady cruise with the CG ``cg_above_hubs`` above the hubs
(:func:`mjsusp.design.linear.driving_half_car_matrices`). ``integral`` adds integral action on the suspension
deflections
(:func:`mjsusp.design.lqr.lqi_gain`): ``true`` takes :func:`mjsusp.design.lqr.default_integral_weights`. A design with
integral
action has gains on the integrated deflections too (:meth:`ControllerDesign.integral_gain`), which the loop must
apply.

``schedule = true`` designs the gains on a grid of cargo masses (``schedule_cargos``, kg, increasing; by default
:data:`mjsusp.design.lqr.SCHEDULE_CARGOS`) and applies them interpolated at the cargo the truck knows it carries
(:meth:`ControllerDesign.law_gains`): the rollout estimates it from the truck's static suspension deflections at rest
(:func:`mjsusp.design.lqr.estimate_cargo`, load sensing; :func:`mjsusp.sim.prepare.sensed_cargo`), not from the run's
spec.

A semi-active design (``approach = "skyhook"``, :mod:`mjsusp.laws.skyhook`) has no LQR gains and no actuator force:
its suspension dampers' coefficients follow Karnopp's skyhook within a range::

    approach = "skyhook"

    [skyhook]                      # each [front, rear], N s/m
    c_sky = [50000.0, 109000.0]    # the skyhook damping
    b_min = [3000.0, 6540.0]       # the damper's range
    b_max = [30000.0, 65400.0]

Its file has none of the LQR keys (``weights``, ``design_cargo``, ``variant``, ``plant``, ``integral``,
``schedule``, ``schedule_cargos``) nor the actuators' limits.

Where each design runs: integral action is run by the complex model's loop (``--mode nonlinear``,
:mod:`mjsusp.sim.kernel`) only, and a design with it is refused in the constant-speed modes
(:meth:`ControllerDesign.check_mode`). Those modes are the thesis's plant: the hubs at the pitch axis's height,
no drive, drag or grade, the static load carried by the springs at zero deflection. There is no steady load for an
integrator to level, the driving plant's gains are designed for a CG above the hubs that those modes do not have,
and their loop stays one matrix product a step. A scheduled design without integral action runs in every mode.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mjsusp.core.errors import InputError
from mjsusp.core.files import read_input_toml
from mjsusp.core.resources import controllers_dir
from mjsusp.laws.design_file import (  # noqa: F401 (the names scripts import from here)
    DEFAULT_DESIGN_CARGO,
    DEFAULT_FORCE_LIMIT,
    DEFAULT_POWER_LIMITS,
    FEEDBACK_APPROACHES,
    FEEDBACK_KEYS,
    MAX_DAMPING,
    MAX_WEIGHT,
    ControllerDesign,
)
from mjsusp.laws.registry import approaches, family_for, file_keys


def design_from_dict(data: dict[str, Any], name: str, source: str | None = None) -> ControllerDesign:
    """Build a ControllerDesign from a design file's contents; ValueError naming any bad key or value. The file's
    ``approach`` names its law family (:mod:`mjsusp.laws.registry`), which reads the rest."""
    source = source or name
    known = {"approach", "description", *file_keys()}
    for key in data:
        if key not in known:
            raise InputError(f"{source}: unknown key {key}")
    approach = data.get("approach")
    if approach not in approaches():
        raise InputError(f"{source}: approach must be one of {', '.join(approaches())}, got {approach!r}")
    return family_for(approach).parse(data, name, source)


def shipped_design_names() -> list[str]:
    """Names of the designs shipped in ``controllers/``."""
    return sorted(path.stem for path in controllers_dir().glob("*.toml"))


def load_design(name_or_path: str | Path) -> ControllerDesign:
    """A shipped design by name (``ride_quality_half``) or a design TOML file by path."""
    text_name = str(name_or_path)
    path = Path(text_name)
    if not (text_name.endswith(".toml") or path.parent != Path(".")):
        path = controllers_dir() / f"{text_name}.toml"
        if not path.is_file():
            raise InputError(
                f"unknown controller {text_name!r}; shipped: {', '.join(shipped_design_names())}, or a .toml file"
            )
    return design_from_dict(read_input_toml(path, "controller file"), name=path.stem, source=str(path))
