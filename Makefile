# affordlearn: `make paper-tables` reproduces every table and figure; `make test` runs the suite.
# Both set themselves up from nothing (venv, packages, the system libraries open3d needs).

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
MODEL  := models/mobilenetv2-12-int8.onnx
SHARED_MODEL := ../shared/models/mobilenetv2-12-int8.onnx
# The labelled real sets the synthetic-to-real table is scored on, each when it exists (one report section each),
# with its rig's settings: doa-rgbd's colour and depth are misregistered (the default margin), cornell-rgbd's
# are registered (segment.registration_px=0).
REAL_CAPTURES := ../shared/data/doa-rgbd ../shared/data/cornell-rgbd
RIG_cornell-rgbd := segment.registration_px=0
# $(call transfer_each,<extra overrides>): one transfer per labelled real set that exists, with its rig's settings,
# side by side (each one's start-up, domain-shift fits and tables use one core; the make fails if any fails).
define transfer_each
	@set -e; pids=; $(foreach real,$(REAL_CAPTURES),if [ -d $(real) ]; then \
		$(BIN)/affordlearn transfer captures=$(real) $(RIG_$(notdir $(real))) $(1) & pids="$$pids $$!"; \
	else echo "no $(real): no synthetic-to-real table on it (affordlearn transfer captures=<labelled real folder>)"; fi;) \
	for pid in $$pids; do wait $$pid; done
endef
export OMP_NUM_THREADS ?= 1
export OPENBLAS_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1

.PHONY: setup system-libs model test test-fast bench paper-tables paper-tables-seeds seed-run lock readme-tables clean-outputs help

# SEED=<n> runs the pipeline with another seed (dataset and splits); unset: the configs' default (base.yaml).
SEED_ARG = $(if $(SEED),seed=$(SEED))
# The seed sweep: the main run's seed plus SEEDS, each extra seed's pipeline in its own outputs root.
SEEDS ?= 1 2
comma := ,
empty :=
space := $(empty) $(empty)

help:
	@echo "make paper-tables   set up, then synth -> extract -> train -> evaluate -> select -> associate -> project -> [transfer] -> report"
	@echo "                    (its run's lock: outputs/paper-tables.lock.json; the checkout stays clean)"
	@echo "make lock           write the tracked paper-tables.lock.json from the latest report's run"
	@echo "make readme-tables  rewrite README.md's and docs/RESULTS.md's tables and figures from the run in paper-tables.lock.json"
	@echo "make test           set up, then run the test suite"
	@echo "make bench          set up, then run every benchmark under benchmarks/"
	@echo "make paper-tables SEED=1   the same with another seed of the dataset and the splits"
	@echo "make paper-tables-seeds    after paper-tables: synth -> evaluate [-> transfer] for SEEDS (default 1 2), the spread over"
	@echo "                           the main run's seed and them (affordlearn seeds), the report again, the lock"

setup: system-libs $(STAMP) model

system-libs:
	@bash scripts/system_libs.sh

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,local]'
	@touch $(STAMP)

# The CNN is never committed: copy it from ../shared when that exists (see README for its source).
model:
	@if [ ! -f $(MODEL) ] && [ -f $(SHARED_MODEL) ]; then \
		mkdir -p models && cp $(SHARED_MODEL) $(MODEL) && echo "copied $(SHARED_MODEL) -> $(MODEL)"; \
	elif [ ! -f $(MODEL) ]; then \
		echo "no CNN model at $(MODEL): CNN-SVM and the material classifier's CNN part will not run (see README)"; \
	fi

test: setup
	$(BIN)/python -m pytest -q

bench: setup
	@set -e; for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b; done

paper-tables: setup
	$(BIN)/affordlearn synth $(SEED_ARG)
	$(BIN)/affordlearn extract $(SEED_ARG)
	$(BIN)/affordlearn train $(SEED_ARG)
# evaluate fills both cores; select, associate and project (one core each, much of it start-up) run beside it
	@$(BIN)/affordlearn evaluate ablation=true $(SEED_ARG) & evaluate=$$!; \
	$(BIN)/affordlearn select $(SEED_ARG) && $(BIN)/affordlearn associate $(SEED_ARG) && \
	$(BIN)/affordlearn project $(SEED_ARG); analysis=$$?; wait $$evaluate && exit $$analysis
	$(call transfer_each,$(SEED_ARG))
	$(BIN)/affordlearn report $(SEED_ARG)
	$(BIN)/affordlearn lock

# One seed of the sweep (SEED required), in outputs/seeds/<SEED>/: Table 1 and the ablation, and the
# synthetic-to-real table when the real captures are there.
seed-run:
	@test -n "$(SEED)" || { echo "make seed-run needs SEED=<n>"; exit 2; }
	$(BIN)/affordlearn synth seed=$(SEED) outputs_root=outputs/seeds/$(SEED)
	$(BIN)/affordlearn extract seed=$(SEED) outputs_root=outputs/seeds/$(SEED)
	$(BIN)/affordlearn train seed=$(SEED) outputs_root=outputs/seeds/$(SEED)
	$(BIN)/affordlearn evaluate ablation=true seed=$(SEED) outputs_root=outputs/seeds/$(SEED)
	$(call transfer_each,seed=$(SEED) outputs_root=outputs/seeds/$(SEED))

# The seed sweep (after paper-tables: its run is the first seed), then the report again with the spread,
# locked (the lock then names the seeds artifact, and readme-tables writes its spread).
paper-tables-seeds: setup
	@set -e; for s in $(SEEDS); do $(MAKE) --no-print-directory seed-run SEED=$$s; done
	$(BIN)/affordlearn seeds $(SEED_ARG) 'seeds.extra=[$(subst $(space),$(comma),$(strip $(SEEDS)))]'
	$(BIN)/affordlearn report $(SEED_ARG)
	$(BIN)/affordlearn lock

# The tracked lock: only this command rewrites it (paper-tables locks its run in outputs/paper-tables.lock.json),
# naming the latest report's run; `make lock readme-tables` then puts that run in the README.
lock: setup
	$(BIN)/affordlearn lock file=paper-tables.lock.json

# The README's Table 1, comparison, ablation, Table 2 and figures, from the tracked lock's run (never by hand).
readme-tables: setup
	$(BIN)/affordlearn readme-tables lock=paper-tables.lock.json readme=README.md

clean-outputs:
	rm -rf outputs/*/ outputs/.multirun
