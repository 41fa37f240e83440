"""The dm_control environment (``mjsusp.env``), tested in the manner of dm_control's own suite tests."""

from __future__ import annotations

import copy
import pickle

import dm_env
import numpy as np
import pytest

from mjsusp import env as truck_env
from mjsusp.core.errors import InputError
from mjsusp.laws.designs import load_design
from mjsusp.model.mjcf import hub_rest_height

SHORT = 1.0  # s, the episode length of the quick tests


def uniform_random_policy(action_spec, seed: int):
    """Actions drawn uniformly within the bounds (as dm_control's suite_test)."""
    random = np.random.RandomState(seed)
    return lambda time_step: random.uniform(action_spec.minimum, action_spec.maximum)


def lqr_policy(environment, design_name: str):
    """u = −G·x from the observed state, G of the design on the environment's truck."""
    gain = load_design(design_name).feedback_gain(environment.physics.truck)
    return lambda time_step: -gain @ time_step.observation["state"]


def zero_policy(time_step):
    return np.zeros(2)


def run_episode(environment, policy) -> tuple[list[dm_env.TimeStep], float]:
    """One whole episode: its time steps and return."""
    time_step = environment.reset()
    steps, total = [time_step], 0.0
    while not time_step.last():
        time_step = environment.step(policy(time_step))
        steps.append(time_step)
        total += time_step.reward
    return steps, total


@pytest.fixture(scope="module")
def environment():
    return truck_env.load("ride_quality", seed=0, episode_length=SHORT)


def test_tasks_and_bad_arguments():
    assert truck_env.TASKS == ("ride_quality", "road_holding")
    with pytest.raises(ValueError, match=r"unknown task 'cornering'.*ride_quality, road_holding"):
        truck_env.load("cornering")
    with pytest.raises(ValueError, match="unknown option 'velocity'"):
        truck_env.load("ride_quality", velocity=20.0)
    with pytest.raises(ValueError, match=r"speed must be a positive number, got -1"):
        truck_env.load("ride_quality", speed=-1.0)
    with pytest.raises(ValueError, match=r"cargo mass 20000 kg is outside"):
        truck_env.load("ride_quality", cargo=20000.0)
    with pytest.raises(ValueError, match=r"control_timestep 0.0015 s must be a whole number of physics timesteps"):
        truck_env.load("ride_quality", control_timestep=0.0015)
    with pytest.raises(ValueError, match=r"episode_length 1.001 s must be a whole number of control steps"):
        truck_env.load("ride_quality", episode_length=1.001)
    with pytest.raises(ValueError, match=r"unknown road 'gravel'"):
        truck_env.load("ride_quality", road="gravel")
    with pytest.raises(ValueError, match=r"seed must be a non-negative integer or None, got -3"):
        truck_env.load("ride_quality", seed=-3)
    with pytest.raises(ValueError, match="environment_kwargs may not set time_limit"):
        truck_env.load("ride_quality", environment_kwargs={"time_limit": 3.0})


def test_action_spec(environment):
    spec = environment.action_spec()
    assert spec.shape == (2,)
    assert spec.dtype == np.float64
    np.testing.assert_array_equal(spec.minimum, [-70000.0, -70000.0])
    np.testing.assert_array_equal(spec.maximum, [70000.0, 70000.0])
    assert spec.name.split("\t") == ["actuator_front", "actuator_rear"]


def test_observation_spec_rewards_and_finite_observations(environment):
    observation_spec = environment.observation_spec()
    assert list(observation_spec) == ["state", "accelerations", "road_preview"]
    assert observation_spec["state"].shape == (8,)
    assert observation_spec["accelerations"].shape == (2,)
    assert observation_spec["road_preview"].shape == (len(truck_env.PREVIEW_DISTANCES),)
    policy = uniform_random_policy(environment.action_spec(), seed=1)
    time_step = environment.reset()
    assert time_step.first() and time_step.reward is None and time_step.discount is None
    for _ in range(100):
        for name, spec in observation_spec.items():
            value = time_step.observation[name]
            assert value.shape == spec.shape and value.dtype == spec.dtype
            assert np.all(np.isfinite(value)), name
        time_step = environment.step(policy(time_step))
        assert isinstance(time_step.reward, float) and 0.0 <= time_step.reward <= 1.0
        assert time_step.discount == 1.0


def test_episode_starts_at_static_equilibrium(environment):
    time_step = environment.reset()
    physics = environment.physics
    np.testing.assert_allclose(time_step.observation["state"], 0.0, atol=1e-9)
    np.testing.assert_allclose(time_step.observation["accelerations"], 0.0, atol=1e-6)
    # the static loads, give or take the tire damper's share of the road's rise under the front wheel (the
    # rough road's first 10 m rise from 0, and the front wheel starts 3.7 m in)
    np.testing.assert_allclose(physics.tire_forces(), physics.truck.static_axle_loads, rtol=1e-2)
    assert physics.drive_speed() == 20.0
    assert environment.task.get_reward(physics) == pytest.approx(1.0, abs=1e-12)  # at rest, no force: no cost


def test_same_seed_same_episodes_other_seed_other_road():
    first = truck_env.load("road_holding", seed=3, episode_length=SHORT)
    second = truck_env.load("road_holding", seed=3, episode_length=SHORT)
    other = truck_env.load("road_holding", seed=4, episode_length=SHORT)

    def observations(environment):
        steps, _ = run_episode(environment, uniform_random_policy(environment.action_spec(), seed=7))
        return np.array([np.concatenate(list(step.observation.values())) for step in steps]), [
            step.reward for step in steps[1:]
        ]

    a, rewards_a = observations(first)
    b, rewards_b = observations(second)
    again, rewards_again = observations(first)  # a second episode of the same environment
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, again)
    assert rewards_a == rewards_b == rewards_again
    c, _ = observations(other)
    assert not np.allclose(a, c)
    assert not np.array_equal(first.physics.truck_model.road_z, other.physics.truck_model.road_z)


def test_road_input_every_substep():
    """Ten physics substeps a control step give what ten control steps of one substep give.

    With one substep a control step the road input is set before every physics step whatever the environment
    does; with ten, a road input set once a control step (dm_control's ``before_step``) would be held over ten
    physics steps (0.2 m of road at 20 m/s) and the runs would part.
    """
    duration = 1.0
    coarse = truck_env.load("ride_quality", seed=5, episode_length=duration, control_timestep=0.01)
    fine = truck_env.load("ride_quality", seed=5, episode_length=duration, control_timestep=0.001)
    coarse_steps, _ = run_episode(coarse, zero_policy)
    fine_steps, _ = run_episode(fine, zero_policy)
    coarse_state = np.array([step.observation["state"] for step in coarse_steps])
    fine_state = np.array([step.observation["state"] for step in fine_steps[::10]])
    assert np.ptp(fine_state[:, 2]) > 1e-3  # the road does move the tires
    np.testing.assert_allclose(coarse_state, fine_state, rtol=0, atol=1e-12)
    # after a control step the tire input is that of the road under the wheels at the step's end (the height
    # half a physics step on, the rate over the physics step), not at its start
    physics = coarse.physics
    coarse.reset()
    coarse.step(np.zeros(2))
    tm, dt = physics.truck_model, physics.timestep()
    x, v = physics.distance_travelled(), physics.drive_speed()
    assert x == pytest.approx(20.0 * 0.01) and v == pytest.approx(20.0)
    z_now, z_mid, z_next = tm.road_height(tm.wheel_x(x + v * dt * np.array([0.0, 0.5, 1.0]))[0])
    expected = tm.tire_stiffness[0] * z_mid + tm.tire_damping[0] * (z_next - z_now) / dt + tm.tire_preload[0]
    assert physics.data.ctrl[tm.tire_front] == pytest.approx(expected, rel=1e-12)
    start_of_step = tm.tire_stiffness[0] * tm.road_height(tm.wheel_x(0.5 * 20.0 * dt)[0]) + tm.tire_preload[0]
    assert abs(physics.data.ctrl[tm.tire_front] - start_of_step) > 10.0  # N


def test_named_quantities_and_copy(environment):
    environment.reset()
    policy = uniform_random_policy(environment.action_spec(), seed=2)
    time_step = None
    for _ in range(50):
        time_step = environment.step(policy(time_step))
    physics = environment.physics
    z_front, z_rear = physics.road_under_wheels()
    rest = hub_rest_height(physics.truck)
    hub_front = physics.sensor("wheel_front_pos")[2] - rest
    assert time_step.observation["state"][2] == pytest.approx(hub_front - z_front, abs=1e-12)
    np.testing.assert_allclose(physics.suspension_deflections(), time_step.observation["state"][[0, 4]])
    x_front = physics.truck_model.wheel_x(physics.distance_travelled())[0]
    expected = physics.truck_model.road_height(x_front + np.array(truck_env.PREVIEW_DISTANCES)) - z_front
    np.testing.assert_allclose(time_step.observation["road_preview"], expected, atol=1e-12)
    forces = policy(time_step)
    environment.step(forces)
    np.testing.assert_allclose(physics.suspension_forces(), np.clip(forces, -70000.0, 70000.0))
    for duplicate in (physics.copy(), pickle.loads(pickle.dumps(physics)), copy.deepcopy(physics)):
        np.testing.assert_array_equal(duplicate.half_car_state(), physics.half_car_state())
        duplicate.step(5)
        physics_after = physics.copy()
        physics_after.step(5)
        np.testing.assert_array_equal(duplicate.half_car_state(), physics_after.half_car_state())


@pytest.mark.slow
@pytest.mark.parametrize("task", truck_env.TASKS)
@pytest.mark.parametrize("cargo", [0.0, 18000.0])
def test_lqr_policy_beats_zero_action(task, cargo):
    environment = truck_env.load(task, seed=0, cargo=cargo, episode_length=5.0)
    _, lqr_return = run_episode(environment, lqr_policy(environment, f"{task}_half"))
    _, zero_return = run_episode(environment, zero_policy)
    assert lqr_return > zero_return


def test_episode_ends_at_its_time_limit():
    environment = truck_env.load("ride_quality", episode_length=0.5, control_timestep=0.005)
    steps, _ = run_episode(environment, zero_policy)
    assert len(steps) - 1 == round(0.5 / 0.005) == 100
    assert all(step.mid() for step in steps[1:-1])
    assert steps[-1].last() and steps[-1].discount == 1.0
    assert environment.physics.time() == pytest.approx(0.5)
    assert environment.step(np.zeros(2)).first()  # the next call starts a new episode


def test_options_and_flat_observation():
    environment = truck_env.load(
        "road_holding",
        seed=1,
        cargo=9000.0,
        road="iso-C",
        speed=15.0,
        episode_length=SHORT,
        environment_kwargs={"flat_observation": True},
    )
    physics = environment.physics
    assert physics.truck.cargo_mass == 9000.0
    assert physics.truck_model.road.name == "iso-C"
    time_step = environment.reset()
    assert physics.drive_speed() == 15.0
    assert time_step.observation["observations"].shape == (8 + 2 + len(truck_env.PREVIEW_DISTANCES),)


# --------------------------------------------------------------------------------------------- bad input, actions


@pytest.fixture(scope="module")
def brief_environment():
    return truck_env.load("ride_quality", seed=0, episode_length=0.02)


@pytest.mark.parametrize("seed", [2**32, 2**70, np.uint64(2**63)], ids=repr)
def test_a_seed_beyond_numpys_randomstate_is_one_input_error(seed):
    with pytest.raises(InputError, match=rf"^seed {int(seed)} is too large: at most 4294967295 \(2\*\*32 - 1"):
        truck_env.load("ride_quality", seed=seed)


def test_the_largest_seed_and_a_numpy_seed_are_taken():
    largest = truck_env.load("ride_quality", seed=truck_env.MAX_SEED, episode_length=0.02)
    assert largest.physics.truck_model.road.seed == 2**32 - 1
    numpy, python = (truck_env.load("ride_quality", seed=s, episode_length=0.02) for s in (np.int64(7), 7))
    assert np.array_equal(numpy.physics.truck_model.road_z, python.physics.truck_model.road_z)
    for bad in (True, -1, 1.0, "7"):
        with pytest.raises(InputError, match="^seed must be a non-negative integer or None, got"):
            truck_env.load("ride_quality", seed=bad)


@pytest.mark.parametrize(
    "action, applied",
    [([1e30, -1e30], [70000.0, -70000.0]), ([np.inf, -np.inf], [70000.0, -70000.0]),
     ([70000.5, -80000], [70000.0, -70000.0]), ((10**30, -(10**30)), [70000.0, -70000.0]),
     (np.array([3, -5], dtype=np.int16), [3.0, -5.0]), ([1234.5, -69999.75], [1234.5, -69999.75])],
    ids=repr,
)  # fmt: skip
def test_an_action_is_clipped_to_the_force_range_and_that_force_is_applied(brief_environment, action, applied):
    environment = brief_environment
    environment.reset()
    environment.step(action)  # 1e30 once raised PhysicsError (MuJoCo's bad-ctrl warning)
    physics, tm = environment.physics, environment.physics.truck_model
    assert physics.suspension_forces().tolist() == applied  # the actuators' force sensors, exactly
    assert physics.data.ctrl[[tm.actuator_front, tm.actuator_rear]].tolist() == applied
    assert np.all(np.isfinite(physics.half_car_state()))


def test_the_physics_clips_a_force_to_its_actuators_range(brief_environment):
    physics = brief_environment.physics
    physics.set_suspension_forces([5e12, -np.inf])
    tm = physics.truck_model
    assert physics.data.ctrl[[tm.actuator_front, tm.actuator_rear]].tolist() == [70000.0, -70000.0]
    with pytest.raises(InputError, match="NaN"):
        physics.set_suspension_forces([np.nan, 0.0])


@pytest.mark.parametrize(
    "action, named",
    [([1.0], r"got shape \(1,\)"), (np.zeros(3), r"got shape \(3,\)"), (np.zeros((2, 1)), r"got shape \(2, 1\)"),
     (np.zeros((1, 2)), r"got shape \(1, 2\)"), (5.0, r"got shape \(\)"), ([], r"got shape \(0,\)"),
     (np.array([1 + 1j, 2.0]), "got dtype complex128"), ([True, False], "got dtype bool"),
     (["1", "2"], "got dtype <U1"), ([None, 1.0], "got dtype object"), ([1.0, [2.0, 3.0]], "got list"),
     ([np.nan, 0.0], r"not be NaN .* got \[nan, 0.0\]"), (np.array([0.0, np.nan]), "not be NaN")],
    ids=repr,
)  # fmt: skip
def test_an_action_of_another_shape_or_dtype_or_with_nan_is_one_input_error(brief_environment, action, named):
    environment = brief_environment
    environment.reset()
    with pytest.raises(InputError, match=rf"^action must .*{named}") as error:
        environment.step(action)
    assert "\n" not in str(error.value)
    assert environment.step(np.zeros(2)).mid()  # the environment steps on after a refused action


def test_options_take_numpy_numbers_as_the_python_numbers_they_are():
    environment = truck_env.load(
        "ride_quality", cargo=np.int64(9000), speed=np.float32(20.0), episode_length=np.float64(0.02),
        tire_liftoff=np.True_,
    )  # fmt: skip
    assert environment.physics.truck.cargo_mass == 9000.0
    environment.reset()
    assert environment.physics.drive_speed() == 20.0
    for option, value, named in (("cargo", True, "cargo must be a number ≥ 0, got True"),
                                 ("speed", np.float64("nan"), "speed must be a positive number, got nan"),
                                 ("tire_liftoff", 1, "tire_liftoff must be true or false, got 1")):  # fmt: skip
        with pytest.raises(InputError, match=f"^{named}$"):
            truck_env.load("ride_quality", **{option: value})


def test_the_environment_drives_the_road_as_a_run_s_wheels_envelop_it():
    """A 0.3 m deep, 0.5 m long pothole in a Road: the environment's truck meets it as a run's does, bridged by the
    wheel (docs/design.md, section 10.17), not as the profile has it."""
    from mjsusp.model.road import Road
    from mjsusp.sim.prepare import tire_road

    x = 0.05 * np.arange(int(400.0 / 0.05) + 1)
    road = Road("pothole", np.where((x > 100.0) & (x < 100.5), -0.3, 0.0))
    environment = truck_env.load("ride_quality", road=road, episode_length=5.0)
    truck = environment.physics.truck_model.truck
    seen = tire_road(truck, road)
    assert seen is not road and seen.z.min() > -0.05  # the envelope bridges the hole
    np.testing.assert_allclose(environment.physics.truck_model.road_z, seen.z, rtol=0, atol=1e-8)  # float32 field
