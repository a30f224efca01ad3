# swarm_teleop -- top-level entry points. See README.md.
#   make deps    install every Debian 12 package the project needs (idempotent)
#   make build   colcon build of the catkin package swarm_teleop
#   make test    deps + build + every test; prints "N passed, N failed"
#   make demo    deps + build + the main job (see README.md)
#   make bench   deps + build + the scenario-runner benchmark, the Python module's and the Gymnasium
#                environment's (scripts/bench_python.py), the campaign's throughput on Dask
#                (scripts/bench_campaign.py), then the wall-clock flight over the
#                multi-host bed (CPU per process and host, hop latencies; root); prints figures,
#                never fails on time
#   make bench-flight  the ROS flight beside cyclictest: latency, CPU, memory (needs make build; root)
#   make campaign  deps + build + the reliability campaigns (docs/reliability.md; about 40 min on both cores,
#                resumable)
#   make fuzz    deps + build + libFuzzer (clang-14, ASan, UBSan) on each harness, FUZZ_SECONDS each
#   make soak    deps + build + 30-min lockstep and 30-min wall-clock ROS flights, memory per process (1 h+)
#   make soak-asan  the lockstep soak on an AddressSanitizer build (build_asan/, install_asan/)
#   make test-realtime  the wall-clock precision tier (rates to 1 %, wake-ups to 2 ms); an idle machine
SHELL := /bin/bash
PY    := /usr/bin/python3
JOBS  ?= 2
COLCON_BUILD_ARGS := --executor sequential \
                     --cmake-args -DPYTHON_EXECUTABLE=$(PY) -DCMAKE_BUILD_TYPE=Release
export ROS_HOSTNAME ?= localhost
export ROS_MASTER_URI ?= http://localhost:11311

.PHONY: deps build test test-realtime demo bench bench-flight campaign fuzz soak soak-asan clean help

help:  # the header above, up to its last comment line
	@awk 'NR > 1 && !/^#/ { exit } NR > 1' Makefile

deps:
	@bash scripts/deps.sh

build: deps
	@MAKEFLAGS=-j$(JOBS) colcon build $(COLCON_BUILD_ARGS)

test: build
	@rm -rf build/swarm_teleop/test_results
	@rc=0; \
	MAKEFLAGS=-j$(JOBS) colcon test --return-code-on-test-failure --event-handlers console_direct+ || rc=$$?; \
	colcon test-result --verbose || true; \
	$(PY) scripts/test_summary.py build/swarm_teleop/test_results || rc=1; \
	exit $$rc

# The wall-clock precision tier (docs/testing.md): the PeriodicLoop wall tests held to the
# precision of an idle machine. Not part of make test, whose margins hold on a busy one.
test-realtime: build
	@rm -rf build/swarm_teleop/test_results
	@rc=0; \
	SWARM_TELEOP_REALTIME_TESTS=1 colcon test --return-code-on-test-failure --event-handlers console_direct+ \
	  --ctest-args -R '_periodic_loop' || rc=$$?; \
	$(PY) scripts/test_summary.py build/swarm_teleop/test_results || rc=1; \
	exit $$rc

demo: build
	@bash scripts/demo.sh

bench: build
	@bash scripts/bench_runner.sh install/swarm_teleop/lib/swarm_teleop/scenario_runner
	@. install/setup.sh && python3 scripts/bench_python.py --repeats 7
	@. install/setup.sh && python3 scripts/bench_campaign.py --runs 40 --repeats 5
	@bash scripts/bench_multihost.sh

# The network grid, then the Monte Carlo campaign's runs (seeds 1..CAMPAIGN_RUNS); both resumable:
# the same command again flies only the flights and seeds not yet in out/campaign_*/results.jsonl.
# Ctrl-C stops the whole target (exit 130; the Monte Carlo runs do not start after an interrupted grid).
CAMPAIGN_RUNS ?= 10000
# CAMPAIGN_SCHEDULER=tcp://HOST:PORT runs both campaigns' flights on that Dask scheduler's workers
# (docs/deployment.md), else on a local cluster of one worker process per core.
CAMPAIGN_SCHEDULER ?=
campaign: build
	@$(PY) scripts/campaign_network.py --out out/campaign_network --plot out/campaign_network/reliability_network.png \
	  $(if $(CAMPAIGN_SCHEDULER),--scheduler $(CAMPAIGN_SCHEDULER)); rc=$$?; [ $$rc -ne 130 ] || exit 130; \
	$(PY) scripts/campaign_montecarlo.py --runs $(CAMPAIGN_RUNS) --out out/campaign_montecarlo \
	  $(if $(CAMPAIGN_SCHEDULER),--scheduler $(CAMPAIGN_SCHEDULER)) || { r=$$?; [ $$r -eq 130 ] && exit 130; rc=1; }; exit $$rc

fuzz: build
	@bash scripts/deps.sh --fuzz
	@bash scripts/fuzz.sh

SOAK_SECONDS ?= 1800
soak: build
	@$(PY) scripts/soak.py --mode both --duration $(SOAK_SECONDS) --out out/soak

# The nodes and the simulator built with -fsanitize=address in a tree of their own.
soak-asan: deps
	@MAKEFLAGS=-j$(JOBS) colcon build --build-base build_asan --install-base install_asan --executor sequential \
	  --cmake-args -DPYTHON_EXECUTABLE=$(PY) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  "-DCMAKE_CXX_FLAGS=-fsanitize=address -fno-omit-frame-pointer" -DCATKIN_ENABLE_TESTING=OFF
	@$(PY) scripts/soak.py --mode lockstep --duration $(SOAK_SECONDS) --prefix install_asan --asan --out out/soak_asan

# No prerequisites on purpose (not part of make test): run make build first.
bench-flight:
	@bash scripts/bench_flight.sh

clean:
	rm -rf build install log build_asan install_asan
