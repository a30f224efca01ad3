#!/usr/bin/env bash
# The Monte Carlo campaign on a Dask cluster across hosts (docs/deployment.md, "Campaigns on a
# cluster"), on the multi-host bed (scripts/multihost_bed.sh: network namespaces joined by a
# bridge with no route out): `dask scheduler` on the ground station, one `dask worker` on each
# of two UAV hosts, the campaign's client on the ground station (--scheduler), talking only over
# the bridge. SEEDS seeds are flown; when a third of them are in results.jsonl, the worker of
# uav1 is killed with SIGKILL, and its tasks must be flown again on uav2's. The results must
# equal those of a one-worker local run of the same seeds, every seed once, none missing; the
# reports equal apart from the wall times. So must those of a local 2-worker run interrupted
# with Ctrl-C (SIGINT to its process group) halfway, then resumed by the same command. The bed
# is torn down at the end, also on failure.
#   test_campaign_cluster.sh PACKAGE_SOURCE_DIR JUNIT_XML_OUT
set -uo pipefail
src=$1 xml=$2
SEEDS=${SEEDS:-60} DURATION=${DURATION:-15}
# shellcheck disable=SC1091
. "$(dirname "$0")/junit.sh"
# shellcheck disable=SC1091
. "$src/scripts/multihost_bed.sh"
suite=campaign_cluster
[ "$(id -u)" = 0 ] || junit_fail "$xml" $suite bed "needs root (network namespaces)"
[ -f "$src/install/setup.sh" ] || junit_fail "$xml" $suite bed "install/setup.sh missing (colcon build first)"
prefix=stc$$ out=$(mktemp -d /tmp/campaign_cluster.XXXXXX)
cleanup() {
  for h in gs uav1 uav2; do
    for p in $(ip netns pids "${prefix}_$h" 2>/dev/null); do kill -9 "$p" 2>/dev/null; done
  done
  bed_down "$prefix" 2
}
trap cleanup EXIT
bed_up "$prefix" 2 || junit_fail "$xml" $suite bed "bed_up failed"
env_sh=". '$src/install/setup.sh' >/dev/null"
sched=tcp://$(bed_addr gs):8786
t0=$(date +%s.%N)
bed_exec "$prefix" gs env DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=2 bash -c "$env_sh; exec dask scheduler --host $(bed_addr gs) --port 8786 --no-dashboard" \
  > "$out/scheduler.log" 2>&1 &
for h in uav1 uav2; do
  bed_exec "$prefix" "$h" bash -c "$env_sh; cd /tmp; exec dask worker $sched --host $(bed_addr $h) --nthreads 1 --no-nanny \
    --name $h --death-timeout 60" > "$out/worker_$h.log" 2>&1 &
done
# The two workers registered (the scheduler's log names each), within 60 s.
for _ in $(seq 600); do
  [ "$(grep -c 'Register worker' "$out/scheduler.log")" -ge 2 ] && break
  sleep 0.1
done
[ "$(grep -c 'Register worker' "$out/scheduler.log")" -ge 2 ] ||
  junit_fail "$xml" $suite workers_registered "the scheduler did not see 2 workers in 60 s" "$(tail -20 "$out"/*.log)"
campaign=(/usr/bin/python3 "$src/scripts/campaign_montecarlo.py" --runs "$SEEDS" --duration "$DURATION")
bed_exec "$prefix" gs bash -c "$env_sh; cd /tmp; exec ${campaign[*]} --scheduler $sched --out $out/cluster" \
  > "$out/cluster.log" 2>&1 &
client=$!
# A third of the seeds done: uav1's worker killed (SIGKILL), its tasks to be flown again on uav2.
killed=""
for _ in $(seq 3000); do
  n=$(cat "$out/cluster/results.jsonl" 2>/dev/null | wc -l)
  if [ "$n" -ge $((SEEDS / 3)) ]; then
    pid=$(ip netns pids "${prefix}_uav1" | head -1)
    [ -n "$pid" ] && kill -9 "$pid" && killed="after $n of $SEEDS results, pid $pid"
    break
  fi
  kill -0 $client 2>/dev/null || break
  sleep 0.1
done
wait $client; rc_cluster=$?
t_cluster=$(awk "BEGIN { printf \"%.1f\", $(date +%s.%N) - $t0 }")
echo "campaign_cluster: cluster run exit $rc_cluster in $t_cluster s; uav1's worker killed ${killed:-NEVER}"
tail -3 "$out/cluster.log"
# The reference: the same seeds on one local worker.
( set +u; . "$src/install/setup.sh" >/dev/null; cd /tmp && "${campaign[@]}" --jobs 1 --out "$out/one" ) > "$out/one.log" 2>&1; rc_one=$?
tail -1 "$out/one.log"
# Interrupted and resumed: the same seeds on a local cluster of 2 workers, Ctrl-C (SIGINT to the
# whole process group, as a terminal sends it) when half of them are in, then the same command.
( set +u; . "$src/install/setup.sh" >/dev/null; cd /tmp && exec setsid "${campaign[@]}" --jobs 2 --out "$out/resumed" ) \
  > "$out/interrupted.log" 2>&1 &
first=$!
for _ in $(seq 3000); do
  [ "$(cat "$out/resumed/results.jsonl" 2>/dev/null | wc -l)" -ge $((SEEDS / 2)) ] && break
  kill -0 $first 2>/dev/null || break
  sleep 0.1
done
kill -INT -- -$first 2>/dev/null
timeout 120 tail --pid=$first -f /dev/null; wait $first; rc_int=$?
( set +u; . "$src/install/setup.sh" >/dev/null; cd /tmp && "${campaign[@]}" --jobs 2 --out "$out/resumed" ) > "$out/resumed.log" 2>&1; rc_res=$?
echo "campaign_cluster: interrupted run exit $rc_int: $(grep 'interrupted' "$out/interrupted.log" | tail -1)"
echo "campaign_cluster: resumed run exit $rc_res: $(grep 'already in' "$out/resumed.log")"
python3 - "$out" "$SEEDS" "$rc_cluster" "$rc_one" "$killed" "$xml" "$t_cluster" "$rc_int" "$rc_res" <<'PY'
import json, os, sys
out, n, rc_c, rc_1, killed, xml, t = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5], sys.argv[6], sys.argv[7]
rc_int, rc_res = int(sys.argv[8]), int(sys.argv[9])
def rows(d):
    p = os.path.join(out, d, "results.jsonl")
    lines = [json.loads(l) for l in open(p)] if os.path.exists(p) else []
    return lines
def report(d):
    p = os.path.join(out, d, "report.md")
    wall = ("This invocation:", "Mean wall time per run")  # the report's only wall-time lines
    return [l for l in open(p) if not l.startswith(wall)] if os.path.exists(p) else None
c, o = rows("cluster"), rows("one")
strip = lambda r: {k: v for k, v in r.items() if k != "wall_s"}
cases = []
def case(name, msg):
    cases.append((name, msg))
    print("campaign_cluster: %s: %s" % (name, "OK" if msg is None else "FAILED: " + msg))
case("cluster_campaign_completed", None if rc_c == 0 else "the cluster run exited %d (%s)" % (rc_c, os.path.join(out, "cluster.log")))
case("worker_killed_partway", None if killed else "the worker was never killed (results came too fast?)")
# The scheduler saw uav1's worker go while it held tasks (they were flown again on uav2).
import re
log = open(os.path.join(out, "scheduler.log")).read()
m = re.search(r"Remove worker <WorkerState '[^']*', name: uav1, status: \w+, memory: \d+, processing: (\d+)>", log)
case("killed_while_processing", None if m and int(m.group(1)) >= 1 else
     "the scheduler's log has no removal of uav1 with tasks in processing (%s)" % (m.group(0) if m else "no removal"))
print("campaign_cluster: %s" % (m.group(0) if m else "no removal of uav1 in the scheduler's log"))
seeds = [r["seed"] for r in c]
dups = sorted({s for s in seeds if seeds.count(s) > 1})
missing = sorted(set(range(1, n + 1)) - set(seeds))
case("every_seed_once", None if not dups and not missing and len(c) == n else "duplicated %s, missing %s" % (dups, missing))
by = lambda rs: {r["seed"]: strip(r) for r in rs}
diff = [s for s in range(1, n + 1) if by(c).get(s) != by(o).get(s)]
case("results_equal_one_worker", None if rc_1 == 0 and len(o) == n and not diff else "one-worker exit %d, %d rows; differing seeds %s" % (rc_1, len(o), diff[:10]))
rc_, ro = report("cluster"), report("one")
case("reports_equal_apart_from_wall_times", None if rc_ and rc_ == ro else "report.md differs (or is missing)")
# Interrupted (exit 130, part of the seeds in the file) and resumed (only the others flown).
r = rows("resumed")
ilog, rlog = open(os.path.join(out, "interrupted.log")).read(), open(os.path.join(out, "resumed.log")).read()
import re
m = re.search(r"(\d+) of the %d seeds already in" % n, rlog)
case("interrupt_then_resume", None if rc_int == 130 and "the same command resumes" in ilog and m and 0 < int(m.group(1)) < n
     and rc_res == 0 else "interrupted run exit %d (130 expected), resumed run exit %d, resumed from %s seeds" % (
         rc_int, rc_res, m.group(1) if m else "no"))
seeds_r = [x["seed"] for x in r]
diff_r = [s for s in range(1, n + 1) if by(r).get(s) != by(o).get(s)]
case("resumed_results_equal_one_worker", None if len(r) == n and len(set(seeds_r)) == n and not diff_r else
     "%d rows, %d seeds; differing from the one-worker run: %s" % (len(r), len(set(seeds_r)), diff_r[:10]))
case("resumed_report_equal", None if report("resumed") and report("resumed") == ro else "report.md of the resumed run differs")
def esc(s):
    return s.replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;")
with open(xml, "w") as f:
    f.write('<?xml version="1.0"?>\n<testsuite name="campaign_cluster" tests="%d" failures="%d" errors="0" time="%s">\n'
            % (len(cases), sum(1 for _, m in cases if m), t))
    for name, msg in cases:
        f.write('  <testcase classname="campaign_cluster" name="%s"%s\n' % (name, "/>" if msg is None else
                '><failure message="%s"/></testcase>' % esc(msg)))
    f.write("</testsuite>\n")
sys.exit(1 if any(m for _, m in cases) else 0)
PY
rc=$?
[ $rc = 0 ] && rm -rf "$out"
exit $rc
