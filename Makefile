# GraspFlow toolchain: the README's commands.
#   make test   install dependencies, configure, build, run the test suite
#   make demo   install dependencies, build, run the staged pipeline on the default object set
SHELL := /bin/bash
BUILD ?= build
JOBS ?= $(shell nproc)
RUNS ?= runs/demo
BIN := $(BUILD)/bin

.PHONY: all deps configure build test demo objects grasps clean help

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

objects: build $(RUNS)/objects/manifest.json
grasps: objects $(RUNS)/grasps/.done

demo: grasps
	@echo "demo: objects in $(RUNS)/objects (manifest.json, meshes/*.ply), labelled grasps in $(RUNS)/grasps/*.h5"

clean:
	rm -rf $(BUILD) $(RUNS)
