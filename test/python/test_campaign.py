"""swarm_teleop.campaign, the campaigns' engine on Dask: on a local cluster of 2 worker processes,
a task that raises (as a run past its wall-time limit does) is run again, a bounded number of
times; one that keeps raising is reported as an error with its seed and written nowhere; every
other seed is in results.jsonl once. A task that kills its worker each time is reported
(KilledWorker) after ALLOWED_FAILURES + 1 deaths, and the restarted workers fly on. Results (the streamed file) resumes, drops a line cut short
and refuses a file of other settings. fly_in_process gives up a run past its limit.
(test_campaign_cluster kills a worker; test_montecarlo_campaign flies the real campaign.)"""
import json
import os
import signal
import sys

import cloudpickle
import pytest

from swarm_teleop.campaign import ALLOWED_FAILURES, Results, open_client, run_seeds
from swarm_teleop.montecarlo import draw, fly_in_process

cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers need not import this file


def attempt_task(seed, settings):
    """A task that books each attempt in settings["dir"]; the seeds in settings["flaky"] raise at
    their first attempt, those in settings["broken"] at every one."""
    path = os.path.join(settings["dir"], "attempts_%d" % seed)
    with open(path, "a") as f:
        f.write("x\n")
    with open(path) as f:
        n = len(f.readlines())
    if seed in settings["broken"] or (seed in settings["flaky"] and n == 1):
        raise TimeoutError("seed %d: more than 0 s of wall time (attempt %d)" % (seed, n))
    return {"seed": seed, "settings": settings, "square": seed * seed}


@pytest.fixture(scope="module")
def client():
    c, cluster = open_client(None, 2)
    yield c
    c.close()
    cluster.close()


def test_a_raising_task_is_retried_then_reported_with_its_seed(client, tmp_path):
    settings = {"dir": str(tmp_path), "flaky": [3, 6], "broken": [5]}
    results = Results(str(tmp_path / "results.jsonl"), settings, True)
    lines = []
    rows, errors = run_seeds(client, attempt_task, list(range(1, 9)), settings, results, label="t", retries=1,
                             progress=lines.append)
    assert [s for s, _ in errors] == [5]
    assert "TimeoutError" in errors[0][1] and "seed 5" in errors[0][1]
    assert any("ERROR seed 5" in l for l in lines)
    assert sorted(rows) == [1, 2, 3, 4, 6, 7, 8]
    assert all(r["square"] == s * s for s, r in rows.items())
    attempts = {s: len(open(tmp_path / ("attempts_%d" % s)).readlines()) for s in range(1, 9)}
    assert attempts == {1: 1, 2: 1, 3: 2, 4: 1, 5: 2, 6: 2, 7: 1, 8: 1}  # retries = 1: two attempts at most
    written = [json.loads(l)["seed"] for l in open(tmp_path / "results.jsonl")]
    assert sorted(written) == [1, 2, 3, 4, 6, 7, 8]  # each once, the error nowhere
    assert sorted(Results(str(tmp_path / "results.jsonl"), settings, False).load()) == sorted(written)
    assert lines[-1].startswith("t:     8 / 8 runs") and "1 errors" in lines[-1]


def deadly_task(seed, settings):
    """A task that kills its worker process (as a segfault or the OOM killer would), each time."""
    with open(os.path.join(settings["dir"], "attempts_%d" % seed), "a") as f:
        f.write("x\n")
    os.kill(os.getpid(), signal.SIGKILL)


def test_a_task_that_kills_its_workers_is_reported_after_the_allowed_deaths(client, tmp_path):
    settings = {"dir": str(tmp_path), "flaky": [], "broken": []}
    results = Results(str(tmp_path / "results.jsonl"), settings, True)
    rows, errors = run_seeds(client, deadly_task, [7], settings, results, label="t", retries=0,
                             progress=lambda m: None)
    assert rows == {} and [s for s, _ in errors] == [7]
    assert errors[0][1].startswith("KilledWorker"), errors[0][1]
    assert len(open(tmp_path / "attempts_7").readlines()) == ALLOWED_FAILURES + 1
    assert not os.path.exists(tmp_path / "results.jsonl") or not open(tmp_path / "results.jsonl").read()
    # the nannies restarted the workers: the cluster flies on
    rows, errors = run_seeds(client, attempt_task, [1, 2, 3], settings, results, label="t", progress=lambda m: None)
    assert sorted(rows) == [1, 2, 3] and not errors


def test_no_retries_means_one_attempt(client, tmp_path):
    settings = {"dir": str(tmp_path), "flaky": [2], "broken": []}
    results = Results(str(tmp_path / "results.jsonl"), settings, True)
    rows, errors = run_seeds(client, attempt_task, [1, 2], settings, results, label="t", retries=0,
                             progress=lambda m: None)
    assert [s for s, _ in errors] == [2] and sorted(rows) == [1]
    assert len(open(tmp_path / "attempts_2").readlines()) == 1


def test_results_resume_drop_a_cut_line_and_refuse_other_settings(tmp_path, capsys):
    path = str(tmp_path / "results.jsonl")
    settings = {"duration_s": 25.0}
    r = Results(path, settings, True, name="t")
    assert r.load() == {}
    for s in (4, 2, 9):
        r.append({"seed": s, "settings": settings, "v": s})
    with open(path, "a") as f:
        f.write('{"seed": 7, "sett')  # what a kill in the middle of a write leaves
    done = Results(path, settings, False, name="t").load()
    assert sorted(done) == [2, 4, 9]
    assert "last line was cut short" in capsys.readouterr().out
    assert open(path).read().endswith('"v": 9}\n')  # the cut line is gone from the file
    with pytest.raises(SystemExit, match="holds runs of other settings"):
        Results(path, {"duration_s": 10.0}, False, name="t").load()
    with pytest.raises(SystemExit, match="a line without its 'flight'"):
        Results(path, settings, False, name="t", key="flight").load()
    with open(path, "a") as f:
        f.write("not json\n")
    with pytest.raises(SystemExit, match=r"results.jsonl:4: not a JSON line"):
        Results(path, settings, False, name="t").load()
    assert Results(path, settings, True, name="t").load() == {}  # fresh: starts over


def test_a_run_past_its_wall_time_limit_is_given_up():
    sc, _ = draw(1, 25.0)
    with pytest.raises(TimeoutError, match="more than 0 s of wall time at t = 1.0 s"):
        fly_in_process(sc, timeout_s=0.0)
