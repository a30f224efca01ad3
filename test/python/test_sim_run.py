"""Flying a scenario through the module: the log and summary against scenario_runner's, the
state's shapes, frames and units, stepping rules, faults, and threads."""
import json
import math
import os
import subprocess
import threading
import time

import numpy as np
import pytest

from swarm_teleop import Sim, without_wall_times


def fly_runner(runner, scenario, out, *sets):
    args = [runner, "--scenario", scenario, "--out", str(out), "--quiet"]
    for s in sets:
        args += ["--set", s]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(str(out), "summary.json")) as f:
        return json.load(f)


@pytest.mark.parametrize("name, dt_s", [("square_passage", 0.02), ("ring_into_wall", 0.05)])
def test_stepped_log_is_byte_identical_to_the_runners(tmp_path, runner, scenarios, name, dt_s):
    path = os.path.join(scenarios, name + ".yaml")
    expected = fly_runner(runner, path, tmp_path / "runner")
    sim = Sim(path, log_path=tmp_path / "log.csv")
    steps = 0
    while not sim.done:
        sim.step(dt_s)
        steps += 1
    summary = sim.summary()
    assert steps == math.ceil(sim.duration_s / dt_s - 1e-9)
    with open(tmp_path / "log.csv", "rb") as a, open(tmp_path / "runner" / "log.csv", "rb") as b:
        ours, theirs = a.read(), b.read()
    assert len(ours) > 100000 and ours == theirs
    assert without_wall_times(summary) == without_wall_times(expected)


def test_run_returns_the_runners_summary(tmp_path, runner, scenarios):
    path = os.path.join(scenarios, "tetrahedron_ground_obstacle.yaml")
    expected = fly_runner(runner, path, tmp_path / "runner", "seed=5")
    expected["ticks"]["log_rows"] = 0  # the runner logged; this run did not (log_rate_hz=0)
    summary = Sim(path, overrides={"seed": 5}, log_rate_hz=0).run()
    assert without_wall_times(summary) == without_wall_times(expected)
    assert summary["uavs_past_line"] == 4 and summary["collisions"] == 0
    assert summary["wall_time_s"] > 0


def test_state_shapes_frames_and_units(scenarios):
    sim = Sim(os.path.join(scenarios, "square_passage.yaml"), log_rate_hz=0)
    s0 = sim.state()
    assert s0.t_s == 0.0 and s0.physics_steps == 0 and not s0.done
    for key in ("uav_pos_ned_m", "uav_vel_ned_mps", "uav_rpy_rad", "est_pos_ned_m", "est_vel_ned_mps", "est_rpy_rad",
                "vp_pos_ned_m", "vp_vel_ned_mps"):
        assert s0[key].shape == (4, 3) and s0[key].dtype == np.float64, key
    for key in ("device_q_m", "device_qdot_mps", "device_tau_N", "hand_force_N", "hand_target_m", "centroid_ned_m",
                "centroid_vel_ned_mps"):
        assert getattr(s0, key).shape == (3,), key
    assert s0.obstacle_distance_m.shape == (4,) and s0.taken_over.shape == (4,) and s0.taken_over.dtype == bool
    assert len(s0.safe_modes) == 4
    assert sorted(s0.keys()) == sorted(s0.as_dict())
    # NED: the square's centroid starts 1.5 m up (z = -1.5) and 6 m South of the wall (x = -6).
    np.testing.assert_allclose(s0.centroid_ned_m, [-6.0, 0.0, -1.5], atol=1e-9)
    assert s0.E_J == pytest.approx(0.5)
    s = None
    for _ in range(250):  # 5 s pushing North at 3.5 cm
        s = sim.step(0.02, hand_target_m=(0.035, 0.0, 0.0))
    assert s.t_s == pytest.approx(5.0) and s.physics_steps == 5000
    assert s.centroid_vel_ned_mps[0] > 0.2            # North, m/s
    assert s.device_q_m[0] == pytest.approx(0.035, abs=0.01)  # the device follows the hand, m
    np.testing.assert_allclose(s.hand_target_m, [0.035, 0.0, 0.0])
    assert np.linalg.norm(s.uav_pos_ned_m - s.est_pos_ned_m, axis=1).max() < 0.05  # estimate vs truth, m
    assert np.abs(s.uav_rpy_rad[:, :2] - s.est_rpy_rad[:, :2]).max() < math.radians(3)  # filter vs truth, rad
    assert np.linalg.norm(s.vp_pos_ned_m - s.uav_pos_ned_m, axis=1).max() < 0.3
    assert s.safe_modes == ["pass_through"] * 4 and s.takeovers == 0
    assert 0.0 < s.min_obstacle_distance_m < 6.0 and s.min_obstacle_distance_m == s.obstacle_distance_m.min()
    assert s.max_edge_error_m < 0.2 and s.E_J > 0.0


def test_stepping_rules(scenarios):
    sim = Sim(os.path.join(scenarios, "square_passage.yaml"), overrides={"duration_s": 1.0}, log_rate_hz=0)
    for bad in (0.0, -0.02, 0.0105, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="whole number"):
            sim.step(bad)
    for bad in ((0.3, 0.0, 0.0), (float("nan"), 0.0, 0.0), (0.01, 0.0), ("a", "b", "c")):
        with pytest.raises(ValueError, match="hand_target_m"):
            sim.step(0.02, hand_target_m=bad)
    assert sim.t_s == 0.0  # nothing moved
    s = sim.step(0.3)
    assert s.t_s == pytest.approx(0.3)
    s = sim.step(0.5)
    assert s.t_s == pytest.approx(0.8)
    s = sim.step(0.5)  # fewer at the end
    assert s.t_s == pytest.approx(1.0) and s.done and sim.done
    with pytest.raises(RuntimeError, match="reached its end"):
        sim.step(0.02)
    first = sim.summary()
    assert sim.summary() is first  # once


def test_faults_from_the_yaml_entries(scenarios):
    faults = [{"kind": "rotor_loss", "uav": 2, "at_s": 4.0}]
    sim = Sim(os.path.join(scenarios, "square_passage.yaml"), overrides={"faults": faults, "duration_s": 8.0},
              log_rate_hz=0)
    taken_at = None
    while not sim.done:
        s = sim.step(0.02)
        if taken_at is None and s.taken_over[1]:
            taken_at = s.t_s
        assert not s.taken_over[[0, 2, 3]].any()  # only the faulted UAV
        if s.t_s <= 4.0:
            assert not s.taken_over.any()
    assert taken_at is not None and 4.0 < taken_at < 4.5
    assert s.safe_modes[1] != "pass_through" and s.takeovers == 1
    summary = sim.summary()
    assert [t["uav"] for t in summary["takeovers"]] == [2]
    t = summary["takeovers"][0]
    assert t["reason"] == "rotor_fault" and 0.0 < t["reaction_s"] < 0.5
    assert taken_at - 0.02 - 1e-9 <= t["at_s"] <= taken_at  # within the 20 ms step that showed it
    assert summary["final_modes"]["2"] == s.safe_modes[1] and summary["final_modes"]["1"] == "pass_through"


def test_steps_release_the_gil(scenarios):
    """While one thread steps a run, another Python thread runs."""
    sim = Sim(os.path.join(scenarios, "square_passage.yaml"), log_rate_hz=0)
    ticks, stop = [0], threading.Event()

    def count():
        while not stop.is_set():
            ticks[0] += 1
            time.sleep(0.001)
    t = threading.Thread(target=count)
    t.start()
    before = ticks[0]
    sim.step(20.0)  # one long call (about 0.1 s of wall time or more)
    during = ticks[0] - before
    stop.set()
    t.join()
    assert during >= 5, "the counting thread ran %d times during the step" % during


def test_runs_in_threads_equal_runs_in_sequence(scenarios):
    path = os.path.join(scenarios, "square_passage.yaml")
    seeds = (1, 2, 3)
    seq = [without_wall_times(Sim(path, overrides={"seed": k, "duration_s": 10.0}, log_rate_hz=0).run()) for k in seeds]
    out = {}

    def fly(k):
        out[k] = without_wall_times(Sim(path, overrides={"seed": k, "duration_s": 10.0}, log_rate_hz=0).run())
    threads = [threading.Thread(target=fly, args=(k,)) for k in seeds]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert [out[k] for k in seeds] == seq
    assert seq[0] != seq[1]  # the seeds matter
