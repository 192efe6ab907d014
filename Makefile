# GraspFlow toolchain: the README's commands.
#   make test   install dependencies, configure, build, run the test suite
#   make demo   install dependencies, build, run the staged pipeline on the default object set
SHELL := /bin/bash
BUILD ?= build
JOBS ?= $(shell nproc)
RUNS ?= runs/demo
BIN := $(BUILD)/bin

.PHONY: all deps configure build test demo objects clean help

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

$(RUNS)/objects/manifest.json: | build
	$(BIN)/gf-datasets generate --output $(RUNS)/objects --per_category $(DEMO_PER_CATEGORY) --seed 0

objects: build $(RUNS)/objects/manifest.json

demo: objects
	@echo "demo: object set in $(RUNS)/objects (manifest.json, meshes/*.ply)"

clean:
	rm -rf $(BUILD) $(RUNS)
