# parr-codegen: the developer's and CI's entry points. `make help` lists them.
PYTHON ?= python3
CLI    := $(PYTHON) -m parr_codegen
GEN    := firmware_stub/generated

.PHONY: help deps install generate test check-generated regenerate firmware bench clean

help:
	@echo "make install          pip-install parr-codegen (editable) with its test extras"
	@echo "make deps             install the ARM toolchain and QEMU (Debian packages) and the Python packages"
	@echo "make generate         regenerate $(GEN)/ from the bundled robot and calibration"
	@echo "make test             install what the tests need, then run every test"
	@echo "make check-generated  fail if the committed generated firmware is stale"
	@echo "make regenerate       recalibration recipe: calibrate -> validate -> generate -> check"
	@echo "make firmware         build the STM32F103 firmware stub (.elf, .bin) and print its size"
	@echo "make bench            instruction counts in an emulated Cortex-M3 -> BENCHMARKS.md"

install:
	$(PYTHON) -m pip install -q -e '.[test]'

deps: install
	bash scripts/install-deps.sh

generate:
	$(CLI) generate --out $(GEN)

test: deps
	$(PYTHON) -m pytest -q

check-generated:
	$(CLI) check --out $(GEN)

clean:
	rm -rf build .pytest_cache
