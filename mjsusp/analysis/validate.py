"""Cross-validation of the MuJoCo truck against the linear model.

Four comparisons, each a list of :class:`Check` rows (case, quantity, error, bound):

* **time domain** — the MuJoCo truck in ``linear`` mode against the linear half car (eq 6-23, physical variant)
  under the same feedback u = −G·x, both driven by the same road velocities under the front and the rear wheel
  (the rear one a wheelbase later). The linear model is integrated exactly for road velocities held over each
  step (the road is linear between its samples). Error: NRMSE = RMS(MuJoCo − linear)/RMS(linear).
* **modes** — MuJoCo linearised at static equilibrium (``mujoco.mjd_transitionFD``, with the rollout's control
  law closed around it, including its use of the previous step's velocities), its discrete eigenvalues taken
  to continuous time (log λ / dt), against eig(A − B·G): natural frequency and damping ratio, mode by mode.
* **static sag** — the truck let down from unloaded springs and tires onto a flat road: the sag of each
  suspension and tire against m·g/k.
* **LQR cost** — the cost ∫zᵀz dt of an initial-condition response in MuJoCo (accelerations from MuJoCo) against
  x0ᵀ·P·x0, for half-car designs designed at the cargo they carry.
* **convergence** — the time-domain errors at dt = 2, 1, 0.5 ms, and their observed order.
* **driving** — the complex model (``nonlinear`` mode) against the ``linear`` mode on a gentle road (ISO B, the
  truck's own 0.3 % slower speed taken out by comparing at the same distance, every step), heave acceleration
  NRMSE within 10 %; its whole-truck energy ledger over the custom road within 0.5 % of the energy dissipated;
  its cruise control within 0.1 m/s of 20 m/s on a flat road. Designs whose closed loop leaves less than
  ``DRIVING_MIN_PITCH_STIFFNESS`` of static pitch stiffness are not compared: under the drive's own forces
  they sit on their bushings (see :func:`mjsusp.design.pitch_stability.pitch_stability`); designs that hold the truck up
  with less than twice the overturning stiffness of Table 1.2's CG height are compared with the CG at the
  hubs' height, as the linear model has it. The levelled designs (``controllers/*_levelled.toml``) are compared
  with the driving plant's own linear response instead, within 5 % (:mod:`mjsusp.analysis.validate_levelled`).

Why the errors are small at 1 ms: see :mod:`mjsusp.laws.controller` (velocities at the middle of the step).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg
import scipy.signal

from mjsusp.analysis.agreement import Check, nrmse  # noqa: F401 (importable from here)
from mjsusp.design.linear import half_car
from mjsusp.design.lqr import design_gains
from mjsusp.design.pitch_stability import pitch_stability
from mjsusp.laws.controller import closed_loop_transition
from mjsusp.laws.designs import ControllerDesign, load_design
from mjsusp.model.road import Road, make_road
from mjsusp.model.vehicle import GRAVITY, Vehicle
from mjsusp.sim.rollout import RunResult, RunSpec, prepare, simulate

QUANTITIES = (
    "zddot_cg",
    "thetaddot",
    "susp_defl_f",
    "susp_defl_r",
    "tire_defl_f",
    "tire_defl_r",
    "act_force_f",
    "act_force_r",
)
#: NRMSE bounds at dt = 1 ms (fractions)
NRMSE_BOUNDS = {
    "zddot_cg": 0.03,
    "thetaddot": 0.05,
    "susp_defl_f": 0.03,
    "susp_defl_r": 0.03,
    "tire_defl_f": 0.03,
    "tire_defl_r": 0.03,
    "act_force_f": 0.03,
    "act_force_r": 0.03,
}
FREQUENCY_BOUND = 0.01  # relative
DAMPING_BOUND = 0.03  # relative
SAG_BOUND = 0.005  # relative
COST_BOUND = 0.03  # relative
CONTROLLERS = (
    "passive",
    "ride_quality_quarter",
    "road_holding_quarter",
    "heavily_road_holding_quarter",
    "ride_quality_half",
    "ride_quality_pitch_half",
    "road_holding_half",
    "heavily_road_holding_half",
)
CARGOS = (0.0, 9000.0, 18000.0)
ROADS = ("iso-C", "sines")


# ------------------------------------------------------------------------------------------ time domain


def linear_response(result: RunResult) -> dict[str, np.ndarray]:
    """The linear half car's response to the run's road, under the run's feedback, at the trace's rows.

    The closed loop ẋ = (A − B·G)·x + L·ż_r is integrated exactly for ż_r held over each physics step (the
    road velocity over the step, as the MuJoCo run has it); x(0) = 0 (both start at static equilibrium).
    """
    run = prepare(result.spec)
    truck, gain, dt = run.truck_model.truck, run.law.gain, result.spec.dt
    model = half_car(truck)
    closed = model.A - model.B @ gain
    c_matrix = np.asarray(model.system.C)[:, :8] - np.asarray(model.system.D)[:, :2] @ gain
    n, m = closed.shape[0], model.L.shape[1]
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = closed, model.L
    transition = scipy.linalg.expm(block * dt)
    rates = run.road_rate[: result.spec.nstep + 1]
    discrete = (transition[:n, :n], transition[:n, n:], np.eye(n), np.zeros((n, m)), dt)
    _, _, x = scipy.signal.dlsim(discrete, rates, x0=np.zeros(n))
    rows = x[:: result.spec.log_every][: result.trace.shape[0]]
    outputs = rows @ c_matrix.T
    response = {name: outputs[:, i] for i, name in enumerate(model.system.output_labels)}
    forces = -rows @ gain.T
    response["act_force_f"], response["act_force_r"] = forces[:, 0], forces[:, 1]
    return response


@dataclass(frozen=True)
class Case:
    """One time-domain case."""

    controller: str
    cargo: float
    road: str
    duration: float = 30.0
    dt: float = 0.001
    seed: int = 1

    @property
    def name(self) -> str:
        return f"{self.controller} {self.cargo:g} kg {self.road} dt {self.dt * 1e3:g} ms"

    def spec(self) -> RunSpec:
        return RunSpec(
            controller=self.controller,
            cargo=self.cargo,
            road=self.road,
            duration=self.duration,
            mode="linear",
            dt=self.dt,
            seed=self.seed,
        )


def time_domain(case: Case, plots: Path | None = None) -> list[Check]:
    """NRMSE of every quantity of one case (the forces only under feedback)."""
    result = simulate(case.spec(), progress=False)
    reference = linear_response(result)
    checks = []
    for quantity in QUANTITIES:
        if quantity.startswith("act_force") and case.controller == "passive":
            continue
        error = nrmse(result.column(quantity), reference[quantity])
        checks.append(Check("time", case.name, quantity, error, NRMSE_BOUNDS[quantity]))
    if plots is not None:
        overlay_plot(result, reference, plots / f"{case.name.replace(' ', '_')}.png", case.name)
    return checks


#: Axis labels of the overlay plots' quantities, with their SI units, and the scale from the trace's unit to it
QUANTITY_LABELS = {
    "zddot_cg": ("heave acceleration z̈cg (m/s²)", 1.0),
    "thetaddot": ("pitch acceleration θ̈ (rad/s²)", 1.0),
    "susp_defl_f": ("front suspension deflection (m)", 1.0),
    "susp_defl_r": ("rear suspension deflection (m)", 1.0),
    "tire_defl_f": ("front tire deflection (m)", 1.0),
    "tire_defl_r": ("rear tire deflection (m)", 1.0),
    "act_force_f": ("front actuator force (kN)", 1e-3),
    "act_force_r": ("rear actuator force (kN)", 1e-3),
}


def overlay_figure(result: RunResult, reference: dict[str, np.ndarray], title: str):
    """The figure of :func:`overlay_plot` (a matplotlib Figure).

    A panel a quantity; quantities that are zero in both runs (a passive truck's actuator forces) have none, and
    the title says so. Each panel's title gives its NRMSE ("n/a" where the linear model's signal is zero).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result.column("t")
    window = t >= t[-1] - 5.0
    shown = [q for q in QUANTITIES if np.any(result.column(q) != 0) or np.any(reference[q] != 0)]
    idle = [q for q in QUANTITIES if q not in shown]
    rows = max(1, math.ceil(len(shown) / 2))
    figure, axes = plt.subplots(rows, 2, figsize=(11, 2.2 * rows + 0.8), sharex=True, squeeze=False)
    for axis, quantity in zip(axes.flat, shown):
        label, scale = QUANTITY_LABELS[quantity]
        axis.plot(
            t[window], scale * reference[quantity][window], color="0.55", lw=3.6, alpha=0.45, label="linear model"
        )
        axis.plot(t[window], scale * result.column(quantity)[window], color="tab:red", lw=0.9, label="MuJoCo")
        error = nrmse(result.column(quantity), reference[quantity])
        verdict = f"NRMSE {100 * error:.2f} %" if math.isfinite(error) else "NRMSE n/a (linear model's signal is 0)"
        axis.set_title(f"{quantity}: {verdict}", fontsize=9)
        axis.set_ylabel(label, fontsize=8)
        axis.tick_params(labelsize=7)
        axis.grid(alpha=0.25)
    for axis in axes.flat[len(shown) :]:
        axis.set_visible(False)
    for axis in axes[-1]:
        axis.set_xlabel("t (s)")
        axis.xaxis.set_tick_params(labelbottom=True)
    if len(shown) % 2:  # the lone last panel's neighbour is hidden: its time axis on the panel above it
        axes[-2 if rows > 1 else -1, 1].set_xlabel("t (s)")
        axes[-2 if rows > 1 else -1, 1].xaxis.set_tick_params(labelbottom=True)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="upper right", bbox_to_anchor=(0.99, 0.995), ncol=2, fontsize=8, frameon=False)
    note = f"; not active (zero in both): {', '.join(idle)}" if idle else ""
    figure.suptitle(f"{title}{note}", x=0.02, ha="left", fontsize=10)
    figure.tight_layout(rect=(0, 0, 1, 0.97))
    return figure


def overlay_plot(result: RunResult, reference: dict[str, np.ndarray], path: Path, title: str) -> None:
    """MuJoCo against the linear model, quantity by quantity, over the last 5 s of the run (PNG)."""
    import matplotlib.pyplot as plt

    figure = overlay_figure(result, reference, title)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=80)
    plt.close(figure)


# ----------------------------------------------------------------------------------------------- modes


def flat_road(length: float = 60.0) -> Road:
    """A flat road, m."""
    return Road("flat", np.zeros(int(round(length / 0.05)) + 1), description=f"flat road, {length:g} m")


def mujoco_modes(controller: str | ControllerDesign, cargo: float, dt: float = 0.001) -> np.ndarray:
    """Continuous-time eigenvalues of the MuJoCo truck under the rollout's control law, 1/s.

    The heave, pitch and suspension degrees of freedom only (the drive and wheel-spin joints are decoupled).
    """
    spec = RunSpec(controller=controller, cargo=cargo, road=flat_road(), duration=1.0, mode="linear", dt=dt, speed=1.0)
    run = prepare(spec)
    transition = closed_loop_transition(run.truck_model, run.law)
    eigenvalues = np.linalg.eigvals(transition)
    eigenvalues = eigenvalues[np.argsort(-np.abs(eigenvalues))][
        : transition.shape[0] // 2
    ]  # the rest: the law's memory
    return np.log(eigenvalues.astype(complex)) / dt


def linear_modes(controller: str | ControllerDesign, cargo: float) -> np.ndarray:
    """Eigenvalues of the linear half car under the design's feedback, 1/s."""
    design = controller if isinstance(controller, ControllerDesign) else load_design(controller)
    truck = Vehicle().loaded(cargo)
    model = half_car(truck)
    return np.linalg.eigvals(model.A - model.B @ design.feedback_gain(truck))


def _frequency_and_damping(eigenvalues: np.ndarray) -> list[tuple[float, float]]:
    """(natural frequency Hz, damping ratio) of each mode (one per complex pair), by frequency."""
    modes = [(abs(v) / (2 * math.pi), -v.real / abs(v)) for v in eigenvalues if v.imag >= -1e-9]
    return sorted(modes)


def modal(controller: str, cargo: float, dt: float = 0.001) -> list[Check]:
    """Frequencies and damping ratios of MuJoCo's modes against the linear model's."""
    mine = _frequency_and_damping(mujoco_modes(controller, cargo, dt))
    reference = _frequency_and_damping(linear_modes(controller, cargo))
    case = f"{controller} {cargo:g} kg dt {dt * 1e3:g} ms"
    if len(mine) != len(reference):
        return [Check("modes", case, "mode count", float(len(mine) - len(reference)), 0.0)]
    checks = []
    for index, ((f_mj, z_mj), (f_lin, z_lin)) in enumerate(zip(mine, reference)):
        label = f"mode {index + 1} ({f_lin:.3g} Hz)"
        checks.append(Check("modes", case, f"{label} frequency", f_mj / f_lin - 1, FREQUENCY_BOUND, f_mj, f_lin))
        checks.append(Check("modes", case, f"{label} damping", z_mj / z_lin - 1, DAMPING_BOUND, z_mj, z_lin))
    return checks


# ------------------------------------------------------------------------------------------ static sag


def static_sag(cargo: float, dt: float = 0.001, duration: float = 40.0) -> list[Check]:
    """Let the truck down from unloaded springs and tires onto a flat road; compare each sag with m·g/k.

    Unloaded, a suspension spring is longer by Ms_axle·g/ks and a tire by (Ms_axle + Mu)·g/kt than at static
    equilibrium (``LoadedTruck``); the run starts there, at rest, and the sag is how far each settles.
    """
    truck = Vehicle().loaded(cargo)
    springs = (
        truck.sprung_mass_front * GRAVITY / truck.front.suspension_stiffness,
        truck.sprung_mass_rear * GRAVITY / truck.rear.suspension_stiffness,
    )
    loads = truck.static_axle_loads
    tires = (loads[0] / truck.front.tire_stiffness, loads[1] / truck.rear.tire_stiffness)
    start = (springs[0], 0.0, tires[0], 0.0, springs[1], 0.0, tires[1], 0.0)
    spec = RunSpec(
        controller="passive",
        cargo=cargo,
        road=flat_road(),
        duration=duration,
        mode="linear",
        dt=dt,
        speed=0.1,
        initial_state=start,
    )
    result = simulate(spec, progress=False)
    checks = []
    for suffix, spring, tire in zip("fr", springs, tires):
        for label, expected in ((f"suspension sag {suffix}", spring), (f"tire sag {suffix}", tire)):
            column = f"{'susp' if label.startswith('suspension') else 'tire'}_defl_{suffix}"
            sag = expected - float(result.column(column)[-1])
            checks.append(
                Check("static", f"{cargo:g} kg", f"{label} (m)", sag / expected - 1, SAG_BOUND, sag, expected)
            )
    return checks


# -------------------------------------------------------------------------------------------- LQR cost


def lqr_cost(weights: str, cargo: float, dt: float = 0.001, duration: float = 20.0) -> list[Check]:
    """The cost of an initial-condition response in MuJoCo against x0ᵀ·P·x0 (half car, designed at ``cargo``).

    The running cost takes MuJoCo's own heave and pitch accelerations and its states.
    """
    gains = design_gains("half", weights, cargo)
    design = ControllerDesign(f"{weights}_half@{cargo:g}", "half", gains.designs[0].weights, cargo)
    lqr = gains.designs[0]
    x0 = np.array([0.02, 0.0, 0.005, 0.0, -0.01, 0.1, 0.003, 0.0])
    spec = RunSpec(
        controller=design,
        cargo=cargo,
        road=flat_road(),
        duration=duration,
        mode="linear",
        dt=dt,
        speed=0.1,
        initial_state=tuple(x0),
        log_rate=1.0 / dt,
    )
    result = simulate(spec, progress=False)
    c = result.column
    states = np.column_stack(
        [
            c("susp_defl_f"),
            c("thetadot"),
            c("tire_defl_f"),
            c("zdot_uf"),
            c("susp_defl_r"),
            c("zdot_cg"),
            c("tire_defl_r"),
            c("zdot_ur"),
        ]
    )
    accelerations = np.column_stack([c("zddot_cg"), c("thetaddot")])
    weights_set = lqr.weights
    running = accelerations**2 @ np.asarray(weights_set.accelerations) + states**2 @ np.asarray(weights_set.states)
    measured = float(np.trapezoid(running, c("t")))
    expected = lqr.cost(x0)
    return [
        Check(
            "cost",
            f"{weights}_half {cargo:g} kg",
            "LQR cost x0'Px0",
            measured / expected - 1,
            COST_BOUND,
            measured,
            expected,
        )
    ]


# ---------------------------------------------------------------------------------------- convergence


def convergence(case: Case, steps: Iterable[float] = (0.002, 0.001, 0.0005)) -> list[Check]:
    """Heave-acceleration NRMSE at each dt, and the observed order between successive dt (bound: order > 0.5)."""
    errors = []
    checks = []
    for dt in steps:
        sized = dataclasses.replace(case, dt=dt)
        error = next(check.error for check in time_domain(sized) if check.quantity == "zddot_cg")
        errors.append((dt, error))
        checks.append(Check("convergence", sized.name, "zddot_cg NRMSE", error, math.inf))
    for (dt_1, e_1), (dt_2, e_2) in zip(errors, errors[1:]):
        order = math.log(e_1 / e_2) / math.log(dt_1 / dt_2)
        # The error must fall as dt falls (order > 0.5), unless it has reached the floor that dt does not
        # touch: the exact kinematics of the MuJoCo truck against the small-angle linear model, a relative
        # error that grows with the road's amplitude (passive, 9 t, 20 s: 0.20 % on ISO C, 0.05 % on ISO B,
        # 1.05 % on the sines road, the same at 1, 0.5 and 0.25 ms). At the floor (below a tenth of the
        # bound) the order is reported but not judged.
        at_floor = order <= 0.5 and e_2 < 0.1 * NRMSE_BOUNDS["zddot_cg"]
        checks.append(
            Check(
                "convergence",
                f"{case.controller} {case.cargo:g} kg {case.road}",
                f"order {dt_1 * 1e3:g}->{dt_2 * 1e3:g} ms",
                0.0 if at_floor else 1.0 / max(order, 1e-9),
                2.0,
                order,
            )
        )
    return checks


# --------------------------------------------------------------------------------------------- the suite

#: The fastest closed-loop poles of the heavily road holding designs are real, up to −731 rad/s: MuJoCo's
#: sampled loop places them within 1 % only at dt ≤ 0.1 ms (at 0.5 ms the half car's 81 and 116 Hz poles are
#: 3.2 % and 6.3 % off, at 0.25 ms 0.8 % and 1.6 %). Their signals agree to 0.4 % already at 1 ms, these modes
#: being critically damped and carrying little of the response.
MODAL_DT = {"heavily_road_holding_half": 0.0001, "heavily_road_holding_quarter": 0.0001}
#: heavily road holding is unstable sampled at 2 ms (spectral radius 1.66 at 9 t): its convergence starts at 1 ms
CONVERGENCE_DT = {"heavily_road_holding_half": (0.001, 0.0005, 0.00025)}
HALF_CAR_COSTS = ("ride_quality", "ride_quality_pitch", "road_holding", "heavily_road_holding")


Job = Callable[[Path | None], list[Check]]  # called with the folder for plots (or None)


DRIVING_NRMSE_BOUND = 0.10  # heave acceleration, complex model against the linear mode
DRIVING_LEDGER_BOUND = 0.005  # energy ledger residual, fraction of the energy dissipated
CRUISE_BOUND = 0.1 / 20.0  # |v − 20 m/s| after 5 s, as a fraction of 20 m/s
DRIVING_MIN_PITCH_STIFFNESS = 50e3  # N m/rad


def driving_geometry(controller: str, cargo: float) -> float | None:
    """The CG height above the hubs (m) at which ``controller`` is compared in the complex model, or None."""
    truck = Vehicle().loaded(cargo)
    stability = pitch_stability(truck, load_design(controller).feedback_gain(truck))
    if stability["pitch_stiffness"] < DRIVING_MIN_PITCH_STIFFNESS:
        return None
    return (
        truck.vehicle.body.cg_above_hubs
        if stability["pitch_stiffness"] >= 2 * stability["overturning_stiffness"]
        else 0.0
    )


def driving_agreement(controller: str, cargo: float, duration: float = 20.0) -> list[Check]:
    """Heave (bounded) and pitch (reported) acceleration NRMSE of the complex model against the linear mode."""
    height = driving_geometry(controller, cargo)
    if height is None:
        return []
    vehicle = dataclasses.replace(Vehicle(), body=dataclasses.replace(Vehicle().body, cg_above_hubs=height))
    road = make_road("iso-B", 20.0 * duration * 1.5, 0)
    runs = {
        mode: simulate(
            RunSpec(
                controller=controller,
                cargo=cargo,
                road=road,
                duration=duration,
                mode=mode,
                vehicle=vehicle,
                log_rate=1000.0,
            ),
            progress=False,
        )
        for mode in ("linear", "nonlinear")
    }
    case = f"{controller} {cargo:g} kg CG {height:g} m above hubs iso-B"
    checks = []
    for quantity, bound in (("zddot_cg", DRIVING_NRMSE_BOUND), ("thetaddot", math.inf)):
        x_linear, linear = runs["linear"].column("x"), runs["linear"].column(quantity)
        x_driving, values = runs["nonlinear"].column("x"), runs["nonlinear"].column(quantity)
        keep = (x_linear > 20.0) & (x_linear < x_driving[-1])
        checks.append(
            Check(
                "driving",
                case,
                f"{quantity} NRMSE",
                nrmse(np.interp(x_linear[keep], x_driving, values), linear[keep]),
                bound,
            )
        )
    return checks


def driving_ledger(controller: str, cargo: float, duration: float = 125.0) -> list[Check]:
    """The complex model's whole-truck energy ledger over the custom road: its residual."""
    result = simulate(
        RunSpec(controller=controller, cargo=cargo, road="custom", duration=duration, mode="nonlinear"), progress=False
    )
    energy = result.summary["energy"]
    return [
        Check(
            "driving",
            f"{controller} {cargo:g} kg custom road {duration:g} s",
            "energy ledger residual",
            energy["balance_residual"],
            DRIVING_LEDGER_BOUND,
            energy["stored_change"],
            energy["supplied"] - energy["dissipated"],
        )
    ]


def cruise_hold(cargo: float, duration: float = 30.0) -> list[Check]:
    """The cruise controller on a flat road: the largest |v − 20 m/s| after 5 s, as a fraction of 20 m/s."""
    result = simulate(
        RunSpec(controller="passive", cargo=cargo, road="flat", duration=duration, mode="nonlinear"), progress=False
    )
    speed = result.column("speed")[result.column("t") > 5.0]
    worst = float(np.max(np.abs(speed - 20.0)))
    return [
        Check(
            "driving",
            f"passive {cargo:g} kg flat road",
            "cruise speed error",
            worst / 20.0,
            CRUISE_BOUND,
            float(np.mean(speed)),
            20.0,
        )
    ]


def _levelled(controller: str, cargo: float, duration: float = 20.0) -> list[Check]:
    from mjsusp.analysis.validate_levelled import levelled_agreement  # it imports Check and nrmse from here

    return levelled_agreement(controller, cargo, duration)


def _levelled_designs() -> tuple[str, ...]:
    from mjsusp.analysis.validate_levelled import LEVELLED

    return LEVELLED


def _time_job(case: Case) -> tuple[str, Job]:
    return case.name, lambda plots: time_domain(case, plots)


def _job(label: str, function: Callable[[], list[Check]]) -> tuple[str, Job]:
    return label, lambda plots: function()


def suite(quick: bool) -> list[tuple[str, Job]]:
    """The comparisons to run, each (label, job); ``quick`` is a subset fast enough for the tests."""
    if quick:
        jobs = [
            _time_job(Case(c, 9000.0, "iso-C", duration=10.0))
            for c in ("passive", "ride_quality_half", "ride_quality_quarter")
        ]
        jobs += [_job(f"modes {c}", lambda c=c: modal(c, 9000.0)) for c in ("passive", "ride_quality_half")]
        jobs += [
            _job("static sag", lambda: static_sag(9000.0)),
            _job("LQR cost", lambda: lqr_cost("ride_quality", 9000.0)),
        ]
        jobs.append(
            _job(
                "convergence",
                lambda: convergence(Case("ride_quality_half", 9000.0, "iso-C", duration=5.0), (0.002, 0.001)),
            )
        )
        jobs.append(_job("driving", lambda: driving_agreement("passive", 9000.0, duration=10.0)))
        jobs.append(_job("levelled", lambda: _levelled("ride_quality_half_levelled", 9000.0, duration=10.0)))
        return jobs
    jobs = []
    for controller in CONTROLLERS:
        for cargo in CARGOS:
            jobs += [_time_job(Case(controller, cargo, road)) for road in ROADS]
            dt = MODAL_DT.get(controller, 0.001)
            jobs.append(_job(f"modes {controller} {cargo:g}", lambda c=controller, m=cargo, dt=dt: modal(c, m, dt)))
    for cargo in CARGOS:
        jobs.append(_job(f"static sag {cargo:g}", lambda m=cargo: static_sag(m)))
        jobs += [_job(f"LQR cost {w} {cargo:g}", lambda w=w, m=cargo: lqr_cost(w, m)) for w in HALF_CAR_COSTS]
    for controller in ("passive", "ride_quality_half", "ride_quality_quarter", "heavily_road_holding_half"):
        case = Case(controller, 9000.0, "iso-C", duration=20.0)
        steps = CONVERGENCE_DT.get(controller, (0.002, 0.001, 0.0005))
        jobs.append(_job(f"convergence {controller}", lambda case=case, steps=steps: convergence(case, steps)))
    for controller in CONTROLLERS:
        jobs += [_job(f"driving {controller} {m:g}", lambda c=controller, m=m: driving_agreement(c, m)) for m in CARGOS]
    for controller in _levelled_designs():
        jobs += [_job(f"levelled {controller} {m:g}", lambda c=controller, m=m: _levelled(c, m)) for m in CARGOS]
    jobs += [
        _job("driving ledger passive", lambda: driving_ledger("passive", 0.0)),
        _job("driving ledger ride_quality_half", lambda: driving_ledger("ride_quality_half", 18000.0)),
    ]
    jobs += [_job(f"cruise {m:g}", lambda m=m: cruise_hold(m)) for m in (0.0, 18000.0)]
    return jobs


def run_suite(quick: bool = False, plots: Path | None = None, progress: bool | None = None) -> list[Check]:
    """Run the validation; with ``plots`` the time-domain cases write their overlay PNGs there."""
    from mjsusp.core import progress as progress_lines

    checks: list[Check] = []
    jobs = suite(quick)
    with progress_lines.bar(len(jobs), "validate", unit="job", enabled=progress) as bar:
        for _, job in jobs:
            checks.extend(job(plots))
            bar.update(1)
    return checks


def format_table(checks: list[Check]) -> str:
    """The checks as a text table: kind, case, quantity, error, bound, verdict."""
    header = ("kind", "case", "quantity", "error", "bound", "")
    rows = []
    for check in checks:
        if check.kind == "convergence" and check.quantity.startswith("order"):
            error, bound = f"order {check.mujoco:.2f}", "> 0.5" if check.error else "(at floor)"
        elif math.isinf(check.bound):
            error, bound = f"{100 * check.error:.3f} %", "-"
        else:
            error, bound = f"{100 * check.error:+.3f} %", f"{100 * check.bound:g} %"
        rows.append((check.kind, check.case, check.quantity, error, bound, "ok" if check.passed else "BROKEN"))
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    return "\n".join("  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in [header, *rows])


def write_results(checks: list[Check], out: Path) -> None:
    """``validation.csv`` and ``validation.json`` in ``out``, each written atomically."""
    import csv
    import io
    import json

    from mjsusp.sim.rollout import write_atomically

    out.mkdir(parents=True, exist_ok=True)
    records = [dict(dataclasses.asdict(check), passed=check.passed) for check in checks]
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(records[0]) if records else ["kind"], lineterminator="\n")
    writer.writeheader()
    writer.writerows(records)
    write_atomically(out / "validation.csv", text.getvalue())
    write_atomically(out / "validation.json", json.dumps(records, indent=1) + "\n")
