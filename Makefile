# safedrive: the two commands a fresh machine needs are `make demo` and `make test`.
# Both set up .venv/ themselves (tools/setup_env.sh, idempotent).
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
BAG ?= bags/kitti_2011_09_26_drive_0052
OUT ?= out
# make demo CAMERA_ONLY=1: the graph with the camera as the only ego-speed source (the
# bag's /vehicle/twist is not played; the graph would not read it anyway).
DEMO_GRAPH := $(if $(filter 1,$(CAMERA_ONLY)),--graph src/safedrive_bringup/config/graph_camera_only.yaml --exclude-topic /vehicle/twist)

# DDS never leaves this machine; each make run gets its own domain unless the user set one.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
ifeq ($(strip $(ROS_DOMAIN_ID)),)
ROS_DOMAIN_ID := $(shell shuf -i 100-199 -n 1)
endif
export ROS_DOMAIN_ID
export FASTRTPS_DEFAULT_PROFILES_FILE ?= $(CURDIR)/src/safedrive_common/safedrive_common/fastdds.xml
export PYTHONUNBUFFERED := 1

.PHONY: env test lint demo bench colcon-test clean eval eval-ranging eval-tracker eval-egomotion danger-scenarios

env:
	@bash tools/setup_env.sh

test: env
	$(PY) -m pytest

lint: env
	$(PY) -m pytest test/test_lint.py

demo: env
	$(VENV)/bin/safedrive-demo --bag $(BAG) --out $(OUT) $(DEMO_GRAPH)

bench: env
	$(VENV)/bin/safedrive-bench --bag $(BAG) --out $(OUT)

# Long evaluations on real KITTI data in ../shared (and the synthetic danger suite); each
# package README quotes what these print. `make eval` runs them all (1-3 minutes).
KITTI ?= ../shared/kitti
TRACKING ?= $(KITTI)/tracking/training

eval: eval-ranging eval-tracker eval-egomotion danger-scenarios

eval-ranging: env
	mkdir -p $(OUT)/ranging
	$(VENV)/bin/safedrive-eval-ranging --kitti-tracking $(TRACKING) --sequences 0001 0003 0005 0007 0009 --out $(OUT)/ranging/held_out --csv $(OUT)/ranging/held_out.csv
	$(VENV)/bin/safedrive-eval-ranging --kitti-tracking $(TRACKING) --out $(OUT)/ranging/all
	$(VENV)/bin/safedrive-eval-ranging --raw-drive $(KITTI)/raw/2011_09_26/2011_09_26_drive_0052_sync --cache .cache/tracker --out $(OUT)/ranging

eval-tracker: env
	mkdir -p $(OUT)/tracker
	$(VENV)/bin/safedrive-eval-tracker --kitti-tracking $(TRACKING) --out $(OUT)/tracker/kitti_tracking.txt --tracks-csv $(OUT)/tracker/tracks.csv
	$(VENV)/bin/safedrive-eval-tracker-noise --kitti-tracking $(TRACKING) | tee $(OUT)/tracker/noise.txt

eval-egomotion: env
	$(VENV)/bin/safedrive-eval-egomotion --kitti $(KITTI) --out $(OUT)/egomotion

danger-scenarios: env
	mkdir -p $(OUT)
	$(VENV)/bin/safedrive-danger-scenarios --seeds 20 --out $(OUT)/danger_scenarios.md

# The ROS user's path: the whole workspace built and tested with colcon (under out/colcon).
# Packages are tested one after another: their tests share this run's ROS domain, and two
# packages' nodes on the same topics at once would hear each other.
# The wheels' ament index and CMake configs live in the venv (safedrive_msgs builds with them).
COLCON := PATH=$(CURDIR)/$(VENV)/bin:$$PATH AMENT_PREFIX_PATH=$(CURDIR)/$(VENV) \
	CMAKE_PREFIX_PATH=$(CURDIR)/$(VENV) $(VENV)/bin/colcon --log-base $(OUT)/colcon/log
COLCON_BASES := --build-base $(OUT)/colcon/build --install-base $(OUT)/colcon/install
colcon-test: env
	$(COLCON) build --symlink-install --base-paths src $(COLCON_BASES)
	$(COLCON) test --base-paths src $(COLCON_BASES) --return-code-on-test-failure \
		--executor sequential \
		--test-result-base $(OUT)/colcon/test_results
	$(COLCON) test-result --verbose --test-result-base $(OUT)/colcon/test_results

clean:
	rm -rf $(OUT) .cache src/*/build src/*/*.egg-info
