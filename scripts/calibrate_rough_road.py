"""Calibrate the rough road's RMS height: RMS heave acceleration of the passive truck on it.

The linear passive half car (``mjsusp.design.linear.half_car``, physical variant), driven at constant speed over
``mjsusp.model.road.rough_road``: the front wheel starts one wheelbase ahead of the road's first sample and the rear
wheel follows it with a delay of wheelbase/speed; the inputs are the road velocities under the wheels. Prints
the RMS of the CG's vertical acceleration for the empty truck and for 18 t of cargo, for a few seeds, and the
height RMS that would give ``--target`` m/s² on the empty truck.

Measured with the defaults (RMS 3.8 mm, cutoff 1 cycle/m, 20 m/s, 180 s, seeds 0…4; mean over the seeds):
cargo 0 → 1.510 m/s² (seeds 1.489…1.524); 18 000 kg cargo → 0.419 m/s² (0.415…0.421).

Run:  python scripts/calibrate_rough_road.py [--speed 20] [--duration 180] [--seeds 5] [--target 1.5]
"""

from __future__ import annotations

import argparse

import control as ct
import numpy as np

from mjsusp.design.linear import half_car
from mjsusp.model import road as roads
from mjsusp.model.vehicle import LoadedTruck, Vehicle


def heave_rms(truck: LoadedTruck, road: roads.Road, speed: float, duration: float) -> float:
    """RMS vertical acceleration of the CG of the passive linear half car over the run, m/s²."""
    dt = road.spacing / speed
    t = dt * np.arange(int(round(duration / dt)) + 1)
    slope = np.gradient(road.z, road.spacing)
    rear = speed * t
    front = rear + truck.wheelbase
    forces = np.zeros((2, t.size))
    road_velocities = speed * np.vstack([np.interp(front, road.x, slope), np.interp(rear, road.x, slope)])
    response = ct.forced_response(half_car(truck).system, t, np.vstack([forces, road_velocities]))
    heave = response.outputs[list(response.output_labels).index("zddot_cg")]
    return float(np.sqrt(np.mean(heave**2)))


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
