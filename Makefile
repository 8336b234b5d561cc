# parr-codegen: the developer's and CI's entry points. `make help` lists them.
PYTHON ?= python3
CLI    := $(PYTHON) -m parr_codegen
GEN    := firmware_stub/generated

.PHONY: help deps install generate test check-generated prove regenerate firmware firmware-qemu bench clean

help:
	@echo "make install          pip-install parr-codegen (editable) with its test extras"
	@echo "make deps             install the ARM toolchain, QEMU, clang, Frama-C, cppcheck, Gappa, Coq, Chromium (Debian) and the Python packages"
	@echo "make generate         regenerate $(GEN)/ from the bundled robot and calibration"
	@echo "make test             install what the tests need, then run every test"
	@echo "make check-generated  fail if the committed generated firmware is stale"
	@echo "make prove            Frama-C Eva (all int32 inputs, 0 alarms) + Gappa (error bounds) + MISRA C (cppcheck) -> build/prove/evidence/report.md"
	@echo "make regenerate       recalibration recipe: calibrate -> validate -> generate, check in build/regenerate/ (MODEL=auto|actuator|paper)"
	@echo "make firmware         build the STM32F103 firmware stub (.elf, .bin) and print its size (BOARD=, DEFS=)"
	@echo "make firmware-qemu    boot the stub's self-test on QEMU's STM32 board (stm32vldiscovery) and report"
	@echo "make bench            instruction counts in an emulated Cortex-M3 -> BENCHMARKS.md"
	@echo "make clean            remove build/, the pytest cache and the firmware stub's build/"

install:
	$(PYTHON) -m pip install -q -e '.[test]'

deps: install
	bash scripts/install-deps.sh

generate:
	$(CLI) generate --out $(GEN)

# -n auto: one pytest-xdist worker per core (the suite is about 20 min of CPU; 11 min on two cores)
test: deps
	$(PYTHON) -m pytest -q -n auto

check-generated:
	$(CLI) check --out $(GEN)

# Generates into build/prove/ (never touches the committed files) and proves that C: same bytes as $(GEN)/
# whenever check-generated passes.
# Then the same proof on an actuator-model calibration made by simulate | calibrate (parr_ik_track with state).
# Both runs share one proof cache (docs/evidence.md): their parr_ik and parr_jacobian are the same program and the
# same Gappa goals, so the second run takes those analyses from the first instead of repeating them.
PROVE_ACT := build/prove/actuator
PROOF_CACHE := build/prove/cache
prove:
	$(CLI) generate --out build/prove/generated --evidence build/prove/evidence --proof-cache $(PROOF_CACHE) \
	    --misra-also firmware_stub/main.c --misra-also firmware_stub/startup.c --misra-also firmware_stub/exercise.c
	mkdir -p $(PROVE_ACT)
	$(CLI) simulate --protocol bidirectional --seed 0 -o $(PROVE_ACT)/run.csv
	$(CLI) calibrate $(PROVE_ACT)/run.csv --model actuator -o $(PROVE_ACT)/calibration.toml
	$(CLI) generate --calibration $(PROVE_ACT)/calibration.toml --out $(PROVE_ACT)/generated \
	    --evidence $(PROVE_ACT)/evidence --proof-cache $(PROOF_CACHE)

# ---- the Cortex-M3 target: firmware stub and the instruction-count bench ----
firmware:
	$(MAKE) -C firmware_stub

firmware-qemu:
	$(MAKE) -C firmware_stub qemu

bench:
	$(CLI) bench --out BENCHMARKS.md

# ---- make regenerate: the recalibration recipe in one step (docs/workflow.md) ----
# calibrate MEAS -> candidate calibration (MODEL: auto, actuator or paper); validate it on VALID; generate and check
# the C from it in the scratch folder $(CAND_DIR)/; only then diff it against CAL, and when the diff says the
# change is significant (exit 1; or CAL does not exist yet, or FORCE=1) install it as CAL, generate OUT from it and
# check OUT; "no significant change" (exit 0) keeps CAL and OUT as they are; bad input (exit 2) stops the recipe.
# Nothing outside the scratch folder is written before the candidate has validated and its C has checked. The defaults run on simulated data inside build/regenerate/ (simulate --run 0 to
# calibrate, --run 1, an independent experiment on the same robot, to validate; --protocol bidirectional when
# MODEL=actuator) and touch nothing committed. VALID defaults to MEAS for real data (in-sample). A real
# recalibration of the shipped firmware:
#   make regenerate MEAS=lab/run.csv VALID=lab/check.csv CAL=parr_codegen/data/calibration.toml OUT=$(GEN)
REGEN     := build/regenerate
SIM_MEAS   = $(REGEN)/measurements.csv
SIM_VALID  = $(REGEN)/validation.csv
CAND_DIR   = $(REGEN)/candidate
CAND       = $(CAND_DIR)/calibration.toml
SEED      ?= 0
MODEL     ?= auto
PROTOCOL  ?= $(if $(filter actuator,$(MODEL)),bidirectional,paper)
MEAS      ?= $(SIM_MEAS)
VALID     ?= $(if $(filter $(SIM_MEAS),$(MEAS)),$(SIM_VALID),$(MEAS))
CAL       ?= $(REGEN)/calibration.toml
OUT       ?= $(REGEN)/generated
REPORT    ?= $(REGEN)/report
ROBOT     ?=
ROBOT_OPT  = $(if $(ROBOT),--robot $(ROBOT))

regenerate:
	@mkdir -p $(CAND_DIR)
ifeq ($(MEAS),$(SIM_MEAS))
	$(CLI) simulate $(ROBOT_OPT) --protocol $(PROTOCOL) --seed $(SEED) --run 0 -o $(SIM_MEAS)
endif
ifeq ($(VALID),$(SIM_VALID))
	$(CLI) simulate $(ROBOT_OPT) --protocol $(PROTOCOL) --seed $(SEED) --run 1 -o $(SIM_VALID)
endif
	$(CLI) calibrate $(MEAS) $(ROBOT_OPT) --model $(MODEL) -o $(CAND) --report $(REPORT)/calibrate
	$(CLI) validate $(VALID) $(ROBOT_OPT) --calibration $(CAND) --report $(REPORT)/validate
	$(CLI) generate $(ROBOT_OPT) --calibration $(CAND) --out $(CAND_DIR)/generated
	$(CLI) check $(ROBOT_OPT) --calibration $(CAND) --out $(CAND_DIR)/generated
	@status=0; \
	if [ -f $(CAL) ]; then $(CLI) diff $(CAL) $(CAND) $(ROBOT_OPT) || status=$$?; fi; \
	if [ $$status -ge 2 ]; then exit $$status; fi; \
	if [ $$status -eq 0 ] && [ -f $(CAL) ] && [ -z "$(FORCE)" ]; then \
	  echo "regenerate: no significant change against $(CAL): it and $(OUT) stay as they are (FORCE=1 installs the candidate)"; \
	else \
	  mkdir -p $(dir $(CAL)) && echo "cp $(CAND) $(CAL)" && cp $(CAND) $(CAL) && \
	  $(CLI) generate $(ROBOT_OPT) --calibration $(CAL) --out $(OUT) && \
	  $(CLI) check $(ROBOT_OPT) --calibration $(CAL) --out $(OUT); \
	fi

clean:
	rm -rf build .pytest_cache
	$(MAKE) -C firmware_stub clean BUILD=build
