"""Campaigns on Dask distributed: many independent seeded runs, spread over the worker processes
of a local cluster (one per core, the default) or of a real one (`dask scheduler` and
`dask worker` processes on other machines), with every result streamed to results.jsonl as it
finishes (docs/deployment.md, "Campaigns on a cluster").

    with session("montecarlo", scheduler=None, workers=None, what="%d runs" % len(seeds)) as (client, n):
        rows, errors = run_seeds(client, task, seeds, settings, results, label="montecarlo")

task(seed, settings) -> row is a function of an importable module (the workers import it by
name) that returns the seed's self-contained row. Only that row comes back. A task whose worker
dies is computed again on another worker, up to ALLOWED_FAILURES times (the scheduler's
distributed.scheduler.allowed-failures); a task that raises (e.g. its run timed out) is retried
up to `retries` times; after that the seed is reported as an error. Each seed is written once.
"""
import contextlib
import json
import os
import signal
import threading
import time

ALLOWED_FAILURES = 2  # worker deaths a task survives (then: KilledWorker, the seed an error)


class Results:
    """results.jsonl: one line per run, keyed by its field `key` (the seed of a Monte Carlo run,
    the flight's name in the network grid), appended as runs finish (flushed and synced), so that
    a campaign stopped at any point loses nothing; load() gives the runs already there, so that
    the same command again resumes."""

    def __init__(self, path, settings, fresh, name="campaign", key="seed"):
        self.path, self.settings, self.name, self.key = path, settings, name, key
        self.lock = threading.Lock()
        if fresh and os.path.exists(path):
            os.remove(path)

    def load(self):
        """The runs already in the file with these settings; a line of other settings is an error.
        A last line cut short by a kill (no newline) is cut off the file: its run is flown again."""
        done = {}
        if not os.path.exists(self.path):
            return done
        with open(self.path, "rb+") as f:
            data = f.read()
            end = data.rfind(b"\n") + 1
            if end < len(data):
                print("%s: %s: its last line was cut short, dropped (its run is flown again)" % (self.name, self.path))
                f.truncate(end)
        with open(self.path) as f:
            for n, line in enumerate(f, 1):
                line = line.strip()
                if not line:
                    continue
                try:
                    r = json.loads(line)
                except ValueError:
                    raise SystemExit("%s: %s:%d: not a JSON line; fix or remove the file" % (self.name, self.path, n))
                if r.get("settings") != self.settings:
                    raise SystemExit("%s: %s holds runs of other settings (%s; now %s): use another --out, or --fresh "
                                     "to start over" % (self.name, self.path, r.get("settings"), self.settings))
                if self.key not in r:
                    raise SystemExit("%s: %s:%d: a line without its %r; fix or remove the file"
                                     % (self.name, self.path, n, self.key))
                done[r[self.key]] = r
        return done

    def append(self, row):
        with self.lock:
            with open(self.path, "a") as f:
                f.write(json.dumps(row, sort_keys=True) + "\n")
                f.flush()
                os.fsync(f.fileno())


def open_client(scheduler=None, workers=None):
    """A Dask client: of the scheduler at `scheduler` (tcp://HOST:PORT), or of a new local
    cluster of `workers` single-threaded worker processes (default: one per core). Returns
    (client, cluster or None); the caller closes both."""
    import dask
    from dask.distributed import Client, LocalCluster
    dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES})
    if scheduler:
        return Client(scheduler, timeout="30s"), None
    n = workers or os.cpu_count() or 1
    # The worker processes start with SIGINT ignored: Ctrl-C reaches the whole process group, and
    # it is the client's to stop the campaign (it closes the cluster), not each worker's traceback.
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address="127.0.0.1:0", silence_logs=40)
    finally:
        if main:
            signal.signal(signal.SIGINT, old)
    return Client(cluster), cluster


@contextlib.contextmanager
def session(label, scheduler, workers, what):
    """open_client(scheduler, workers), a line naming the cluster, its workers and its dashboard
    ("label: what on ..."), and the client and its cluster closed at the end, also on Ctrl-C.
    Yields (client, number of workers)."""
    client, cluster = open_client(scheduler, workers)
    try:
        n = len(client.scheduler_info()["workers"])
        dash = dashboard_of(client)
        print("%s: %s on %s (%d workers)%s" % (label, what, scheduler or "a local cluster", n,
                                               ", dashboard %s" % dash if dash else ""), flush=True)
        yield client, n
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def dashboard_of(client):
    try:
        return client.dashboard_link
    except Exception:  # no dashboard (bokeh missing, or disabled)
        return None


def _print(line):
    print(line, flush=True)


def run_seeds(client, task, seeds, settings, results, label="campaign", retries=1, progress=_print,
              bad=lambda row: False):
    """Runs task(seed, settings) for every seed on the cluster, appends each row to results as it
    comes, prints a progress line with an ETA. Returns (rows by seed, [(seed, error)])."""
    from dask.distributed import as_completed
    futures = client.map(task, seeds, [settings] * len(seeds), key=["%s-%d" % (label, s) for s in seeds],
                         retries=retries, pure=False)
    seed_of = {f.key: s for f, s in zip(futures, seeds)}
    rows, errors, failing = {}, [], 0
    t0, n = time.time(), len(seeds)
    every = max(1, n // 50)
    for fut in as_completed(futures):
        seed = seed_of[fut.key]
        try:
            row = fut.result()
        except Exception as e:  # the task raised `retries` + 1 times, or its workers died (KilledWorker)
            row = None
            errors.append((seed, "%s: %s" % (type(e).__name__, str(e)[-300:])))
            progress("%s: ERROR seed %d: %s" % (label, seed, errors[-1][1]))
        finally:
            fut.release()
        if row is not None:
            results.append(row)
            rows[seed] = row
            failing += bool(bad(row))
        d = len(rows) + len(errors)  # the progress line also when the last task to end is an error
        if d == n or d % every == 0:
            el = time.time() - t0
            progress("%s: %5d / %d runs, %6.0f s elapsed, ETA %6.0f s, %d failing the bar so far, %d errors"
                     % (label, d, n, el, el / d * (n - d), failing, len(errors)))
    return rows, errors
