# mission_manager — the two commands of the README are `make demo` and `make test`.
# Every target sets up from nothing first (scripts/setup.sh is idempotent, ~1 s when done).
SHELL := /bin/bash
SCENARIO ?= mission

.PHONY: setup test check demo plan bench clean

setup:
	./scripts/setup.sh

test:
	./scripts/test.sh

# Lint and the core tests only (no DDS), on both cores: after every change.
check:
	./scripts/check.sh

# The main job: fly a scenario of config/ in simulation over DDS; report in out/<scenario>/.
demo: setup
	source scripts/env.sh && mission-demo config/$(SCENARIO).yaml --out out/$(SCENARIO)

# The offline planner on a scenario of config/: summary on stdout, JSON in out/.
plan: setup
	source scripts/env.sh && mission-plan config/$(SCENARIO).yaml --json out/plan-$(SCENARIO).json

bench: setup
	source scripts/env.sh && python bench/bench_plan.py

clean:
	rm -rf .venv build install log out
