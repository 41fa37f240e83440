"""Calibrate the rough road's RMS height: RMS heave acceleration of the passive truck on it.

The linear passive half car of the thesis's eqs 6-19…6-22 (8 states: CG heave, pitch, front and rear unsprung
heights and their velocities; the physical equations, not the thesis's printed A matrix), driven at constant
speed over ``mjsusp.road.rough_road``: the front wheel starts one wheelbase ahead of the road's first sample and
the rear wheel follows it with a delay of wheelbase/speed. Both tires take the road height and the road
velocity (their damping). Prints the RMS of the CG's vertical acceleration for the empty truck and for 18 t of
cargo, for a few seeds, and the height RMS that would give ``--target`` m/s² on the empty truck.

Measured with the defaults (RMS 3.8 mm, cutoff 1 cycle/m, 20 m/s, 180 s, seeds 0…4; mean over the seeds):
cargo 0 → 1.510 m/s² (seeds 1.489…1.524); 18 000 kg cargo → 0.419 m/s² (0.415…0.421).

Run:  python scripts/calibrate_rough_road.py [--speed 20] [--duration 180] [--seeds 5] [--target 1.5]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import scipy.signal

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mjsusp import road as roads  # noqa: E402
from mjsusp.vehicle import LoadedTruck, Vehicle  # noqa: E402


def half_car(truck: LoadedTruck) -> scipy.signal.StateSpace:
    """The passive half car (eqs 6-19…6-22).

    State [z_cg, θ, z_uf, z_ur, ż_cg, θ̇, ż_uf, ż_ur] (m, rad, m/s, rad/s), input [z_rf, z_rr, ż_rf, ż_rr]
    (m, m/s), output z̈_cg (m/s²).
    """
    a, b = truck.cg_to_front, truck.cg_to_rear
    f, r = truck.front, truck.rear
    mass = np.diag([truck.sprung_mass, truck.pitch_inertia, f.unsprung_mass, r.unsprung_mass])
    susp_f, susp_r = np.array([1.0, a, -1.0, 0.0]), np.array([1.0, -b, 0.0, -1.0])  # Z_A − Z_uf, Z_B − Z_ur
    tire_f, tire_r = np.array([0.0, 0.0, 1.0, 0.0]), np.array([0.0, 0.0, 0.0, 1.0])  # Z_uf, Z_ur
    stiffness = (
        f.suspension_stiffness * np.outer(susp_f, susp_f)
        + r.suspension_stiffness * np.outer(susp_r, susp_r)
        + f.tire_stiffness * np.outer(tire_f, tire_f)
        + r.tire_stiffness * np.outer(tire_r, tire_r)
    )
    damping = (
        f.suspension_damping * np.outer(susp_f, susp_f)
        + r.suspension_damping * np.outer(susp_r, susp_r)
        + f.tire_damping * np.outer(tire_f, tire_f)
        + r.tire_damping * np.outer(tire_r, tire_r)
    )
    road_force = np.column_stack(
        [f.tire_stiffness * tire_f, r.tire_stiffness * tire_r, f.tire_damping * tire_f, r.tire_damping * tire_r]
    )
    inverse = np.linalg.inv(mass)
    a_matrix = np.block([[np.zeros((4, 4)), np.eye(4)], [-inverse @ stiffness, -inverse @ damping]])
    b_matrix = np.vstack([np.zeros((4, 4)), inverse @ road_force])
    return scipy.signal.StateSpace(a_matrix, b_matrix, a_matrix[4:5], b_matrix[4:5])


def heave_rms(truck: LoadedTruck, road: roads.Road, speed: float, duration: float) -> float:
    """RMS vertical acceleration of the CG over the run, m/s²."""
    dt = road.spacing / speed
    t = dt * np.arange(int(round(duration / dt)) + 1)
    slope = np.gradient(road.z, road.spacing)
    rear = speed * t
    front = rear + truck.wheelbase
    inputs = np.column_stack(
        [
            road.height(front),
            road.height(rear),
            speed * np.interp(front, road.x, slope),
            speed * np.interp(rear, road.x, slope),
        ]
    )
    _, y, _ = scipy.signal.lsim(half_car(truck), inputs, t)
    return float(np.sqrt(np.mean(y**2)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", type=float, default=20.0, help="m/s")
    parser.add_argument("--duration", type=float, default=180.0, help="s")
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1")
    parser.add_argument("--target", type=float, default=1.5, help="m/s², empty truck")
    args = parser.parse_args()
    vehicle = Vehicle()
    length = args.speed * args.duration + vehicle.wheelbase
    print(
        f"rough road: RMS {roads.ROUGH_RMS * 1e3:g} mm, cutoff {roads.ROUGH_CUTOFF:g} cycles/m, "
        f"{args.speed:g} m/s, {args.duration:g} s, seeds 0..{args.seeds - 1}"
    )
    empty_mean = 0.0
    for cargo in (0.0, 18000.0):
        truck = vehicle.loaded(cargo)
        values = [
            heave_rms(truck, roads.rough_road(length, seed), args.speed, args.duration) for seed in range(args.seeds)
        ]
        mean = float(np.mean(values))
        empty_mean = mean if cargo == 0.0 else empty_mean
        print(
            f"cargo {cargo:7.0f} kg (Ms {truck.sprung_mass:.1f} kg, J {truck.pitch_inertia:.2f} kg m², "
            f"a {truck.cg_to_front:.4f} m, b {truck.cg_to_rear:.4f} m): heave acceleration RMS "
            f"{mean:.3f} m/s² (seeds: {', '.join(f'{v:.3f}' for v in values)})"
        )
    needed = roads.ROUGH_RMS * args.target / empty_mean
    print(f"RMS height for {args.target:g} m/s² on the empty truck: {needed * 1e3:.2f} mm")


if __name__ == "__main__":
    main()
