# GraspFlow toolchain: the README's commands.
#   make test   install dependencies, configure, build, run the test suite
#   make demo   install dependencies, build, run the staged pipeline on the default object set
SHELL := /bin/bash
BUILD ?= build
JOBS ?= $(shell nproc)
RUNS ?= runs/demo
BIN := $(BUILD)/bin

.PHONY: all deps configure build test sanitize fuzz faults demo study objects grasps observations mined models report real-report ablations study-ablations test-slurm million clean help

all: build

help:
	@echo "make test | make demo | make build | make sanitize | make fuzz | make faults | make test-slurm | make million | make clean   (BUILD=$(BUILD) RUNS=$(RUNS) JOBS=$(JOBS))"

deps:
	bash scripts/install-deps.sh

# Order-only on deps: under make -j the configure must wait for the packages.
$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

configure: deps $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j$(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

# ---- the staged pipeline (each stage reads the previous stage's files) ----
DEMO_PER_CATEGORY ?= 3
DEMO_ANTIPODAL ?= 2000
DEMO_RANDOM ?= 500
DEMO_FAR ?= 50

# DEMO_COMPOSITES > 0 adds that many random composite objects (unions of primitives, not a paper
# category; docs/procedural_objects.md) to the set, split train/test like the others.
DEMO_COMPOSITES ?= 0
# DEMO_PART_DENSITIES=true: hammers with steel heads and wooden handles, scissors with steel blades
# (gf-datasets generate --part_densities; the simulator's centre of mass follows). Off by default.
DEMO_PART_DENSITIES ?= false
$(RUNS)/objects/manifest.json: | build
	$(BIN)/gf-datasets generate --output $(RUNS)/objects --per_category $(DEMO_PER_CATEGORY) --seed 0 \
	  --part_densities $(DEMO_PART_DENSITIES)
	$(if $(filter-out 0,$(DEMO_COMPOSITES)),$(BIN)/gf-datasets generate --output $(RUNS)/objects \
	  --categories composite --per_category $(DEMO_COMPOSITES) --seed 0)

# Resumable: an interrupted run continues where it stopped when make is run again.
$(RUNS)/grasps/.done: $(RUNS)/objects/manifest.json
	$(BIN)/gf-datagen --objects $(RUNS)/objects --output $(RUNS)/grasps --seed 0 \
	  --antipodal $(DEMO_ANTIPODAL) --random $(DEMO_RANDOM) --far $(DEMO_FAR)
	touch $@

DEMO_CLOUDS ?= 8
DEMO_MINE_PARENTS ?= 100

# Partial clouds as a robot's depth cameras see them: 4 views fused per cloud, 1024 points.
$(RUNS)/observations/.done: $(RUNS)/objects/manifest.json
	$(BIN)/gf-datasets render --objects $(RUNS)/objects --output $(RUNS)/observations --seed 0 \
	  --clouds $(DEMO_CLOUDS)
	touch $@

# Positive and hard-negative mining of the training objects' grasps (resumable like datagen).
$(RUNS)/mined/.done: $(RUNS)/grasps/.done
	$(BIN)/gf-augment --objects $(RUNS)/objects --grasps $(RUNS)/grasps --output $(RUNS)/mined \
	  --seed 0 --split train --max_parents $(DEMO_MINE_PARENTS)
	touch $@

# The held-out objects mined the same way, fewer parents: never trained on, only the classifiers'
# held-out local-set metrics (hard-negative TNR at TPR 0.8, AUC within a grasp's perturbations).
DEMO_HELDOUT_PARENTS ?= 25
$(RUNS)/mined_heldout/.done: $(RUNS)/grasps/.done
	$(BIN)/gf-augment --objects $(RUNS)/objects --grasps $(RUNS)/grasps --output $(RUNS)/mined_heldout \
	  --seed 0 --split test --max_parents $(DEMO_HELDOUT_PARENTS)
	touch $@

# The stability classifiers: robust (rigid augmentation, pose loss, mined data) and standard.
# model.pt is rewritten every epoch, so a stamp marks a finished run; a rerun resumes.
# One thread: libtorch's workers wait for each other on 2 shared cores (docs/train.md).
DEMO_TRAIN_FLAGS ?= --threads 1
$(RUNS)/models/robust/.done: $(RUNS)/grasps/.done $(RUNS)/observations/.done $(RUNS)/mined/.done \
  $(RUNS)/mined_heldout/.done
	$(BIN)/gf-train --config configs/train/robust.json --objects $(RUNS)/objects \
	  --grasps $(RUNS)/grasps --observations $(RUNS)/observations --mined $(RUNS)/mined \
	  --heldout_mined $(RUNS)/mined_heldout \
	  --output $(RUNS)/models/robust --seed 0 $$(test -d $(RUNS)/models/robust/checkpoints && echo --resume) \
	  $(DEMO_TRAIN_FLAGS)
	touch $@

$(RUNS)/models/standard/.done: $(RUNS)/grasps/.done $(RUNS)/observations/.done \
  $(RUNS)/mined_heldout/.done
	$(BIN)/gf-train --config configs/train/standard.json --objects $(RUNS)/objects \
	  --grasps $(RUNS)/grasps --observations $(RUNS)/observations \
	  --heldout_mined $(RUNS)/mined_heldout \
	  --output $(RUNS)/models/standard --seed 0 $$(test -d $(RUNS)/models/standard/checkpoints && echo --resume) \
	  $(DEMO_TRAIN_FLAGS)
	touch $@

# The grasp sampler: the 6-DoF GraspNet VAE on the training objects' positives (mined ones too);
# gf-evaluate's samplers then start with it (vae+gpd+uniform: GPD fills what the VAE cannot place).
DEMO_VAE_FLAGS ?= --threads 1 --epochs 25
$(RUNS)/models/vae/.done: $(RUNS)/grasps/.done $(RUNS)/observations/.done $(RUNS)/mined/.done
	$(BIN)/gf-train --config configs/train/vae.json --objects $(RUNS)/objects \
	  --grasps $(RUNS)/grasps --observations $(RUNS)/observations --mined $(RUNS)/mined \
	  --output $(RUNS)/models/vae --seed 0 $$(test -d $(RUNS)/models/vae/checkpoints && echo --resume) \
	  $(DEMO_VAE_FLAGS)
	touch $@

# On-policy data (issue 16), DEMO_ONPOLICY=1: the base sampler and the flow run on the training objects
# with the robust model, the simulator judges what they produce (gf-evaluate --training_output), and
# the robust classifier is trained again from scratch with those grasps added (gf-train --onpolicy);
# the report then evaluates that model. One round.
DEMO_ONPOLICY ?= 0
DEMO_ONPOLICY_FLAGS ?= --grasps 8 --steps 20 --samplers gpd+uniform --methods S
$(RUNS)/onpolicy/.done: $(RUNS)/models/robust/.done
	$(BIN)/gf-evaluate --objects $(RUNS)/objects --observations $(RUNS)/observations \
	  --model $(RUNS)/models/robust --output $(RUNS)/onpolicy/report --split train --protocol sim \
	  --seed 1 --render_grasps 0 --training_output $(RUNS)/onpolicy/grasps --training_round 1 \
	  $(DEMO_ONPOLICY_FLAGS)
	touch $@

$(RUNS)/models/robust_onpolicy/.done: $(RUNS)/onpolicy/.done
	$(BIN)/gf-train --config configs/train/robust.json --objects $(RUNS)/objects \
	  --grasps $(RUNS)/grasps --observations $(RUNS)/observations --mined $(RUNS)/mined \
	  --heldout_mined $(RUNS)/mined_heldout --onpolicy $(RUNS)/onpolicy/grasps \
	  --output $(RUNS)/models/robust_onpolicy --seed 0 \
	  $$(test -d $(RUNS)/models/robust_onpolicy/checkpoints && echo --resume) $(DEMO_TRAIN_FLAGS)
	touch $@

ROBUST_MODEL = $(RUNS)/models/$(if $(filter 1,$(DEMO_ONPOLICY)),robust_onpolicy,robust)

# Both evaluation protocols on the held-out objects (gf-evaluate calls gf-refine's RunRefine), small:
# sim (5 base grasps per object refined by S, S+T, S+E, MH and GraspNet) and robot (1 placement per object
# in a resting pose, the top 5 of 100 samples by S refined by S, S+E, S+E+H), 20 steps. Sized to keep
# the demo within 10 minutes on 2 cores (the smoothed S gradient costs 13 forward passes a step; the
# sampler about 5 s per 100 grasps); the demo leaves out the standard model and S-standard, which
# `make study` runs (DEMO_STANDARD=1).
DEMO_EVAL_FLAGS ?= --grasps 5 --steps 20 --samplers vae+gpd+uniform --methods S,S+T,S+E,MH,GraspNet \
  --placements 1 --robot_samples 100 --robot_top 5 --robot_steps 20
DEMO_STANDARD ?= 0
EVAL_MODELS = $(ROBUST_MODEL)/.done $(RUNS)/models/vae/.done $(if $(filter 1,$(DEMO_STANDARD)),$(RUNS)/models/standard/.done)
EVAL_STANDARD = $(if $(filter 1,$(DEMO_STANDARD)),--standard_model $(RUNS)/models/standard)
$(RUNS)/report/report.md: $(EVAL_MODELS)
	$(BIN)/gf-evaluate --objects $(RUNS)/objects --observations $(RUNS)/observations \
	  --model $(ROBUST_MODEL) $(EVAL_STANDARD) --vae_model $(RUNS)/models/vae \
	  --output $(RUNS)/report --seed 0 $(DEMO_EVAL_FLAGS)

# Real meshes (issue 16): the curated list of assimp-testmodels meshes imported into an object set of
# their own (each row its size and split) and rendered; real-report evaluates the list's test rows with
# the pipeline's models, as the report does the procedural test objects. (Their train rows are not
# trained on yet: gf-train reads one object set.)
REAL_LIST ?= configs/objects/assimp_real_meshes.tsv
REAL = $(RUNS)/real
$(REAL)/objects/manifest.json: $(REAL_LIST) | build
	bash scripts/import-real-meshes.sh $(REAL_LIST) $(REAL)/objects $(BIN)/gf-datasets

$(REAL)/observations/.done: $(REAL)/objects/manifest.json
	$(BIN)/gf-datasets render --objects $(REAL)/objects --output $(REAL)/observations --seed 0 \
	  --clouds $(DEMO_CLOUDS)
	touch $@

$(REAL)/report/report.md: $(EVAL_MODELS) $(REAL)/observations/.done
	$(BIN)/gf-evaluate --objects $(REAL)/objects --observations $(REAL)/observations --split test \
	  --model $(ROBUST_MODEL) $(EVAL_STANDARD) --vae_model $(RUNS)/models/vae \
	  --output $(REAL)/report --seed 0 $(DEMO_EVAL_FLAGS)

# Ablations (issue 16): which step bought what. Each variant is the robust classifier with one step
# of issue 16 left out (or refined with the other gradient); every variant refines the same base
# grasps of the test objects with S in the sim protocol, and ablations.md is the table
# (scripts/ablation-table.sh). `make ablations`, or `make study-ablations` at the study's size.
ABL = $(RUNS)/ablations
ABLATION_EVAL_FLAGS ?= --protocol sim --methods S --samplers gpd+uniform --grasps 10 --steps 30 \
  --render_grasps 0
ROBUST_DATA = --objects $(RUNS)/objects --grasps $(RUNS)/grasps --observations $(RUNS)/observations \
  --heldout_mined $(RUNS)/mined_heldout --seed 0

# Before issue 16: hard negatives 30 % of an epoch, no ranking pairs.
$(RUNS)/models/robust_before16/.done: $(RUNS)/models/robust/.done
	$(BIN)/gf-train --config configs/train/robust.json $(ROBUST_DATA) --mined $(RUNS)/mined \
	  --hard_negative_share 0.3 --rank_weight 0 --output $(RUNS)/models/robust_before16 \
	  $$(test -d $(RUNS)/models/robust_before16/checkpoints && echo --resume) $(DEMO_TRAIN_FLAGS)
	touch $@

# Without the mined perturbations (and so without local sets to pair).
$(RUNS)/models/robust_nomined/.done: $(RUNS)/models/robust/.done
	$(BIN)/gf-train --config configs/train/robust.json $(ROBUST_DATA) \
	  --output $(RUNS)/models/robust_nomined \
	  $$(test -d $(RUNS)/models/robust_nomined/checkpoints && echo --resume) $(DEMO_TRAIN_FLAGS)
	touch $@

# $(1) variant, $(2) model folder, $(3) extra gf-evaluate flags
define ABLATION_EVAL
$(ABL)/$(1)/outcomes.csv: $(2)/.done
	$$(BIN)/gf-evaluate --objects $$(RUNS)/objects --observations $$(RUNS)/observations --model $(2) \
	  --output $(ABL)/$(1) --seed 0 $$(ABLATION_EVAL_FLAGS) $(3)
endef
ABLATIONS = robust=$(RUNS)/models/robust autograd=$(RUNS)/models/robust \
  before16=$(RUNS)/models/robust_before16 no_mined=$(RUNS)/models/robust_nomined \
  onpolicy=$(RUNS)/models/robust_onpolicy standard=$(RUNS)/models/standard
$(eval $(call ABLATION_EVAL,robust,$(RUNS)/models/robust,))
$(eval $(call ABLATION_EVAL,autograd,$(RUNS)/models/robust,--s_gradient autograd --s_score point))
$(eval $(call ABLATION_EVAL,before16,$(RUNS)/models/robust_before16,))
$(eval $(call ABLATION_EVAL,no_mined,$(RUNS)/models/robust_nomined,))
$(eval $(call ABLATION_EVAL,onpolicy,$(RUNS)/models/robust_onpolicy,))
$(eval $(call ABLATION_EVAL,standard,$(RUNS)/models/standard,))

$(ABL)/ablations.md: $(foreach a,$(ABLATIONS),$(ABL)/$(firstword $(subst =, ,$(a)))/outcomes.csv)
	bash scripts/ablation-table.sh $(ABL) $(ABLATIONS) > $@.partial
	mv $@.partial $@
	cat $@

objects: build $(RUNS)/objects/manifest.json
grasps: objects $(RUNS)/grasps/.done
observations: objects $(RUNS)/observations/.done
mined: grasps $(RUNS)/mined/.done $(RUNS)/mined_heldout/.done
models: observations mined $(EVAL_MODELS)
report: models $(RUNS)/report/report.md
real-report: models $(REAL)/report/report.md
ablations: models $(ABL)/ablations.md

# The demo's classifiers (the robust one, 24 epochs, and the VAE) train side by side, one thread
# each, whatever -j the demo was started with: the data stages first, then the models in a
# make of two jobs, then the report.
demo:
	$(MAKE) observations mined
	$(MAKE) -j2 $(EVAL_MODELS)
	$(MAKE) report
	@echo "demo: objects in $(RUNS)/objects, grasps in $(RUNS)/grasps, observations in $(RUNS)/observations,"
	@echo "      mined grasps in $(RUNS)/mined, models in $(RUNS)/models, the report in $(RUNS)/report/report.md"

# A larger run for the paper's comparisons on held-out objects (see README, "make study").
# Run with -j2: the two classifiers then train side by side, one thread each.
# 30,500 candidates per object: 2.44 million labelled, 326k simulated (issue 16, item 2). The
# classifiers train with their configs' recipe (24 epochs x 8,000 samples, chosen on validation
# objects; docs/train.md), as in the demo.
STUDY_VARS = RUNS=runs/study DEMO_STANDARD=1 DEMO_PER_CATEGORY=8 DEMO_ANTIPODAL=25000 DEMO_RANDOM=5000 \
  DEMO_FAR=500 \
  DEMO_MINE_PARENTS=200 DEMO_HELDOUT_PARENTS=50 DEMO_TRAIN_FLAGS="--threads 1" \
  DEMO_VAE_FLAGS="--threads 1 --epochs 30" \
  DEMO_EVAL_FLAGS="--grasps 6 --steps 30 --samplers vae+gpd+uniform,gpd+uniform --placements 2 --robot_top 10"
study:
	$(MAKE) demo $(STUDY_VARS)
study-ablations:
	$(MAKE) ablations $(STUDY_VARS)

# ---- sanitizers (issue 19, part 1; not in make test) ----
# Every test suite (readers, importer, the stages' drivers) built with AddressSanitizer and
# UndefinedBehaviorSanitizer in its own folder and run; any report fails the target, and so does
# an allocation above 1 GiB; every suite runs, the failed ones are named at the end. Suppressions:
# third-party code only, each with its reason (scripts/sanitize/asan.supp, lsan.supp, ubsan.supp).
SANITIZE_BUILD ?= build-sanitize
SANITIZE_FLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
# -Og -g1 (line tables) rather than -O2 -g: CGAL's templates compile 2.8 times faster (65 s
# against 181 s for core/mesh_repair.cc), which is what lets every suite fit in CI.
# EIGEN_MALLOC_ALREADY_ALIGNED: Eigen turns to its own over-aligned allocations when it sees ASan,
# while Debian's PCL (no ASan) frees with plain free(); the executable's copy of Eigen's inline
# allocator interposes PCL's, and ASan reported PCL's RANSAC freeing a pointer that our
# handmade_aligned_malloc had offset. ASan's malloc is 16-byte aligned on x86-64, what Eigen needs.
SANITIZE_OPT := -Og -g1 -DNDEBUG -DEIGEN_MALLOC_ALREADY_ALIGNED=1
SANITIZE_TESTS ?= core/gf_core_tests datasets/gf_datasets_tests datagen/gf_datagen_tests \
  augment/gf_augment_tests train/gf_train_tests refine/gf_refine_tests evaluate/gf_evaluate_tests

sanitize: deps
	cmake -S . -B $(SANITIZE_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$(SANITIZE_OPT)" -DCMAKE_C_FLAGS_RELWITHDEBINFO="$(SANITIZE_OPT)" \
	  -DCMAKE_CXX_FLAGS="$(SANITIZE_FLAGS)" -DCMAKE_C_FLAGS="$(SANITIZE_FLAGS)" \
	  -DCMAKE_EXE_LINKER_FLAGS="$(SANITIZE_FLAGS)"
	cmake --build $(SANITIZE_BUILD) -j$(JOBS) --target $(notdir $(SANITIZE_TESTS))
	failed=""; for t in $(SANITIZE_TESTS); do \
	  echo "== $$t under ASan+UBSan"; start=$$(date +%s); \
	  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:max_allocation_size_mb=1024:suppressions=$(CURDIR)/scripts/sanitize/asan.supp \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/scripts/sanitize/lsan.supp \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:suppressions=$(CURDIR)/scripts/sanitize/ubsan.supp \
	    $(SANITIZE_BUILD)/tests/$$t || failed="$$failed $$t"; \
	  echo "== $$t: $$(( $$(date +%s) - start )) s"; \
	done; \
	if [ -n "$$failed" ]; then echo "make sanitize: failed:$$failed"; exit 1; fi

# libFuzzer targets of every reader of outside data (tests/fuzz/readers_fuzz.cc, model_file_fuzz.cc), built by clang with
# ASan+UBSan in build-fuzz/ and each run for FUZZ_SECONDS from seeds made by the toolchain itself
# (scripts/fuzz.sh; findings in FUZZ_WORK/findings). Not part of .ci/run: docs/reliability.md.
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60
FUZZ_WORK ?= /tmp/gf-fuzz
FUZZ_FLAGS := -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer

fuzz: build
	bash scripts/install-deps.sh --fuzz
	cmake -S . -B $(FUZZ_BUILD) -DGF_FUZZ=ON -DGF_BUILD_TESTS=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_CXX_FLAGS="$(FUZZ_FLAGS)" -DCMAKE_C_FLAGS="$(FUZZ_FLAGS)"
	cmake --build $(FUZZ_BUILD) -j$(JOBS)
	bash scripts/fuzz.sh --seconds $(FUZZ_SECONDS) --fuzz_bin $(FUZZ_BUILD)/fuzz --bin $(BIN) \
	  --work $(FUZZ_WORK)

# Faults injected into datagen, augment, render, train and evaluate (scripts/faults.sh; needs root).
FAULTS_WORK ?= /tmp/gf-faults
faults: build
	bash scripts/faults.sh --bin $(BIN) --work $(FAULTS_WORK)

# A one-node Slurm cluster of its own (munged, slurmctld, slurmd; every file in a temporary folder,
# stopped at the end) runs the datagen and augment arrays of scripts/slurm/; their files must be
# byte-identical to one process's (scripts/slurm/local-cluster.sh). Needs root and slurm-wlm, munge.
# SLURM_TEST_FLAGS=--with-train adds a 2-process gf-train job (train.sbatch); --keep keeps the folder.
SLURM_TEST_FLAGS ?=
# A million labelled candidates (410 objects generated, x 2,500) with time, rate, peak memory and file sizes, and a
# run killed with -9 halfway that must end byte-identical (scripts/million.sh; README, "make million").
MILLION_FLAGS ?=
million: build
	bash scripts/million.sh --bin $(BIN) --runs runs/million $(MILLION_FLAGS)

SLURM_TEST_FLAGS ?= --with-train
test-slurm: build
	bash scripts/install-deps.sh --slurm
	bash scripts/slurm/local-cluster.sh --build $(BUILD) $(SLURM_TEST_FLAGS)

clean:
	rm -rf $(BUILD) $(RUNS)
