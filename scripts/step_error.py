"""The time step's error in the complex model's energy comparison against passive: a design and passive on one
road and cargo at 1, 0.5 and 0.25 ms, with what the achievable study reports of each pair (``mjsusp.study.
achievable``): the engine's work plus the actuators' supply per km against passive's, and the same with both
trucks' dampers regenerative (less what they could recover), kJ/km, beside each run's ledger residual.

    python scripts/step_error.py --design FILE_OR_NAME --cargo 18000 [--road iso-C] [--duration 30] [--seed 0]

README quotes it for the achievable study's 18 000 kg design (its design file and run settings from the study's
``pareto.csv``; DIR the folder of ``mjsusp experiment achievable``):
``--design DIR/designs/quarter_levelled_002.toml --cargo 18000``.
"""

from __future__ import annotations

import argparse

from mjsusp.rollout import RunSpec, simulate_many

STEPS = (1e-3, 5e-4, 2.5e-4)  # s


def per_km(summary: dict) -> tuple[float, float]:
    """The engine's work plus the actuators' supply per km, and the same less the dampers' recoverable, kJ/km."""
    energy, distance = summary["energy"], summary["driving"]["distance"]
    total = energy["engine"] + energy["actuator_drawn"]
    return total / distance, (total - energy["damper_recoverable"]) / distance


def rows(design: str, cargo: float, road: str, duration: float, seed: int, speed: float = 20.0) -> list[dict]:
    """Each step: the design's figures against passive (kJ/km) and both runs' residuals."""
    out = []
    for dt in STEPS:
        specs = [RunSpec(controller=name, cargo=cargo, road=road, speed=speed, duration=duration, mode="nonlinear",
                         seed=seed, dt=dt) for name in ("passive", design)]  # fmt: skip
        passive, active = (result.summary for result in simulate_many(specs, progress=False))
        (plain_p, regenerative_p), (plain_a, regenerative_a) = per_km(passive), per_km(active)
        out.append({
            "dt": dt,
            "vs_passive": plain_a - plain_p,
            "vs_passive_regenerative": regenerative_a - regenerative_p,
            "residual_passive": passive["energy"]["balance_residual"],
            "residual_design": active["energy"]["balance_residual"],
        })  # fmt: skip
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", required=True, help="a shipped design's name or a design file")
    parser.add_argument("--cargo", type=float, required=True, help="kg")
    parser.add_argument("--road", default="iso-C")
    parser.add_argument("--duration", type=float, default=30.0, help="s")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print("| dt (ms) | vs passive (kJ/km) | both regenerative (kJ/km) | residuals (passive, design) |")
    print("| --- | --- | --- | --- |")
    for row in rows(args.design, args.cargo, args.road, args.duration, args.seed):
        print(f"| {row['dt'] * 1e3:g} | {row['vs_passive']:+.2f} | {row['vs_passive_regenerative']:+.2f} | "
              f"{row['residual_passive']:+.1e}, {row['residual_design']:+.1e} |")  # fmt: skip


if __name__ == "__main__":
    main()
