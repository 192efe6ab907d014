# GraspFlow toolchain: the README's commands.
#   make test   install dependencies, configure, build, run the test suite
#   make demo   install dependencies, build, run the staged pipeline on the default object set
SHELL := /bin/bash
BUILD ?= build
JOBS ?= $(shell nproc)
RUNS ?= runs/demo
BIN := $(BUILD)/bin

.PHONY: all deps configure build test demo objects grasps observations mined clean help

all: build

help:
	@echo "make test | make demo | make build | make clean   (BUILD=$(BUILD) RUNS=$(RUNS) JOBS=$(JOBS))"

deps:
	bash scripts/install-deps.sh

$(BUILD)/CMakeCache.txt:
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

$(RUNS)/objects/manifest.json: | build
	$(BIN)/gf-datasets generate --output $(RUNS)/objects --per_category $(DEMO_PER_CATEGORY) --seed 0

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

objects: build $(RUNS)/objects/manifest.json
grasps: objects $(RUNS)/grasps/.done
observations: objects $(RUNS)/observations/.done
mined: grasps $(RUNS)/mined/.done

demo: grasps observations mined
	@echo "demo: objects in $(RUNS)/objects (manifest.json, meshes/*.ply), labelled grasps in $(RUNS)/grasps/*.h5,"
	@echo "      observations in $(RUNS)/observations/*.h5, mined grasps in $(RUNS)/mined/*.h5"

clean:
	rm -rf $(BUILD) $(RUNS)
