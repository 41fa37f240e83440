"""The package's LQR designs as policies of the dm_control environment (``mjsusp.env``), against zero action.

For each task, one episode of each policy: zero action (the passive truck), and u = −G·x from the observed
state for each design (G = ``design.feedback_gain(truck)``, the design's gains at its design cargo applied to
the environment's truck). Prints each episode's return, its mean reward per step and the RMS of the LQR cost
output |z| (the square root of the task's instantaneous cost).

Usage: ``python scripts/env_lqr_policy.py [--cargo KG] [--road rough] [--speed 20] [--episode-length 10]
[--control-timestep 0.002] [--seed 0] [--designs ride_quality_half,road_holding_half,ride_quality_quarter]``
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable

os.environ.setdefault("MUJOCO_GL", "disable")  # nothing is rendered: no OpenGL backend (nor GLFW's warning)

import dm_env  # noqa: E402
import numpy as np  # noqa: E402

from mjsusp import env as truck_env  # noqa: E402
from mjsusp.laws.designs import load_design  # noqa: E402

DEFAULT_DESIGNS = ("ride_quality_half", "road_holding_half", "ride_quality_quarter")
Policy = Callable[[dm_env.TimeStep], np.ndarray]


def zero_action(time_step: dm_env.TimeStep) -> np.ndarray:
    """No active force (the passive truck), N."""
    return np.zeros(2)


def design_policy(environment, design_name: str) -> Policy:
    """u = −G·x on the observed half-car state, N."""
    gain = load_design(design_name).feedback_gain(environment.physics.truck)
    return lambda time_step: -gain @ time_step.observation["state"]


def run_episode(environment, policy: Policy) -> tuple[float, int, float]:
    """One episode: return, number of steps, RMS of |z| over the steps."""
    time_step = environment.reset()
    total, steps, cost = 0.0, 0, 0.0
    while not time_step.last():
        time_step = environment.step(policy(time_step))
        total += time_step.reward
        steps += 1
        cost += environment.task.instantaneous_cost(environment.physics)
    return total, steps, float(np.sqrt(cost / steps))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cargo", type=float, default=0.0, help="kg")
    parser.add_argument("--road", default="rough")
    parser.add_argument("--speed", type=float, default=20.0, help="m/s")
    parser.add_argument("--episode-length", type=float, default=truck_env.DEFAULT_EPISODE_LENGTH, help="s")
    parser.add_argument("--control-timestep", type=float, default=truck_env.CONTROL_TIMESTEP, help="s")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--designs", default=",".join(DEFAULT_DESIGNS), help="comma-separated design names")
    args = parser.parse_args()
    designs = [name for name in args.designs.split(",") if name]

    print(
        f"cargo {args.cargo:g} kg, road {args.road} (seed {args.seed}), {args.speed:g} m/s, "
        f"{args.episode_length:g} s episodes, control every {args.control_timestep * 1e3:g} ms"
    )
    for task in truck_env.TASKS:
        environment = truck_env.load(
            task,
            seed=args.seed,
            cargo=args.cargo,
            road=args.road,
            speed=args.speed,
            episode_length=args.episode_length,
            control_timestep=args.control_timestep,
        )
        policies: dict[str, Policy] = {"zero action (passive)": zero_action}
        policies.update({name: design_policy(environment, name) for name in designs})
        print(f"\ntask {task}")
        print(f"  {'policy':24s} {'return':>10s} {'mean reward':>12s} {'RMS |z|':>9s}")
        baseline = None
        for name, policy in policies.items():
            total, steps, rms = run_episode(environment, policy)
            baseline = total if baseline is None else baseline
            versus = "" if name == "zero action (passive)" else f"  {total - baseline:+.1f} against zero action"
            print(f"  {name:24s} {total:10.1f} {total / steps:12.4f} {rms:9.3f}{versus}")


if __name__ == "__main__":
    main()
