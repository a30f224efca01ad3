"""The Gymnasium environments: Gymnasium's own checker, deterministic resets, a vector
environment of 2, and the safety claim: whatever the operator does (200 episodes of a uniformly
random one), the team does not crash."""
import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="gymnasium is in the project's .venv (make deps)")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import swarm_teleop  # noqa: E402,F401  (registers the environments)

IDS = ("swarm_teleop/TeleopPassage-v0", "swarm_teleop/TeleopTetrahedron-v0")


@pytest.mark.parametrize("env_id", IDS)
def test_check_env(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (17,) and env.action_space.shape == (3,)
    np.testing.assert_allclose(env.action_space.high, 0.06)
    env.close()


def rollout(env, seed, n=150):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(1234)  # the same actions for every rollout
    out = [obs]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(rng.uniform(-0.06, 0.06, 3).astype(np.float32))
        out.append(np.append(obs, r))
        if term or trunc:
            break
    return np.array(out[0]), np.vstack(out[1:])


@pytest.mark.parametrize("randomize", [False, True])
def test_reset_seed_is_deterministic(randomize):
    env = gym.make(IDS[0], randomize=randomize)
    a0, a = rollout(env, 7)
    b0, b = rollout(env, 7)
    c0, c = rollout(env, 8)
    assert np.array_equal(a0, b0) and np.array_equal(a, b)
    assert not np.array_equal(a, c)  # the seed draws the noise
    if randomize:
        assert not np.array_equal(a0, c0)  # ... and the start
    else:
        assert np.array_equal(a0, c0)  # one start
    env.close()


def test_pushing_operator_gets_through():
    env = gym.make(IDS[0])
    obs, info = env.reset(seed=1)
    total, steps = 0.0, 0
    while True:
        obs, r, term, trunc, info = env.step(np.array([0.035, 0.0, 0.0], dtype=np.float32))
        total += r
        steps += 1
        if term or trunc:
            break
    assert term and info["through"] and info["contacts"] == 0 and info["separations"] == 0
    assert 10.0 < info["t_s"] < 25.0 and steps == round(info["t_s"] / 0.02)
    assert total > 10.0  # progress plus the bonus
    env.close()


def test_vector_env_of_two():
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make(IDS[0]) for _ in range(2)])
    obs, info = envs.reset(seed=[3, 4])
    assert obs.shape == (2, 17)
    for _ in range(50):
        obs, r, term, trunc, info = envs.step(envs.action_space.sample())
    assert obs.shape == (2, 17) and r.shape == (2,) and np.isfinite(obs).all()
    assert not np.array_equal(obs[0], obs[1])
    envs.close()


def random_episodes(first_seed, n):
    """n episodes of a uniformly random operator, one process: (contacts, separations, through, steps)."""
    import gymnasium as gym_  # in the pool's worker process
    import swarm_teleop  # noqa: F401
    env = gym_.make(IDS[0], randomize=True)
    rng = np.random.default_rng(first_seed)
    contacts = separations = through = steps = 0
    for k in range(n):
        env.reset(seed=first_seed + k)
        while True:
            obs, r, term, trunc, info = env.step(rng.uniform(-0.06, 0.06, 3))
            steps += 1
            if term or trunc:
                break
        contacts += info["contacts"]
        separations += info["separations"]
        through += info["through"]
    env.close()
    return contacts, separations, through, steps


def test_random_operator_never_crashes_the_team():
    """200 episodes of a uniformly random operator (a new hand target anywhere in the device's
    cube every 20 ms, randomised starts and gaps, 30 s each; two processes of 100), to the end:
    0 contacts, 0 separations."""
    import multiprocessing
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        parts = pool.starmap(random_episodes, [(1000, 100), (2000, 100)])
    contacts, separations, through, steps = (sum(p[i] for p in parts) for i in range(4))
    print("random operator: 200 episodes, %d steps, %d contacts, %d separations, %d through"
          % (steps, contacts, separations, through))
    assert steps >= 200 * 1500 * 0.5  # the episodes ran (most to the 30 s end)
    assert (contacts, separations) == (0, 0)


def test_registered_whichever_is_imported_first_and_the_package_imports_neither():
    import subprocess
    import sys
    code = {"package alone": "import sys, swarm_teleop; print('gymnasium' in sys.modules, 'numpy' in sys.modules)",
            "package first": "import swarm_teleop, gymnasium as gym; gym.make('%s'); print('ok')" % IDS[0],
            "gymnasium first": "import gymnasium as gym, swarm_teleop; gym.make('%s'); print('ok')" % IDS[1]}
    out = {k: subprocess.run([sys.executable, "-c", c], check=True, capture_output=True, text=True).stdout.strip()
           for k, c in code.items()}
    assert out == {"package alone": "False False", "package first": "ok", "gymnasium first": "ok"}
