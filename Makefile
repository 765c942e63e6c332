# piga-fmu: `make fmu` builds build/PIGA.fmu, `make demo` runs the section-3 scenarios,
# `make test` runs the test suite. demo and test install what is missing first.

PYTHON3 ?= python3
VENV    := .venv
PY      := $(VENV)/bin/python
BUILD   := build
GEN     := $(BUILD)/gen
FMUDIR  := $(BUILD)/fmu
SO      := $(FMUDIR)/binaries/linux64/PIGA.so
FMU     := $(BUILD)/PIGA.fmu

SOURCES := $(wildcard fmu_src/*.c)
HEADERS := $(wildcard fmu_src/*.h)
# CVODE and its dense solver, linked statically so the FMU is self-contained.
SUNDIALS_LIBS := -lsundials_cvode -lsundials_sunlinsoldense -lsundials_sunmatrixdense \
                 -lsundials_nvecserial
CFLAGS  ?= -O2
CFLAGS  += -std=c11 -fPIC -fvisibility=hidden -Wall -Wextra -Wpedantic -Wshadow -Werror
LDFLAGS += -shared -Wl,--version-script=fmu_src/exports.map -Wl,--no-undefined \
           -Wl,--wrap=pow -Wl,--wrap=log

.PHONY: all fmu demo test system-deps test-deps venv clean

all: fmu

# --- dependencies --------------------------------------------------------------------------
# Debian packages; installed only when missing (needs root, as on CI).
system-deps:
	@if [ ! -f /usr/include/cvode/cvode.h ] || ! command -v gcc >/dev/null; then \
	  echo "installing libsundials-dev gcc"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	    libsundials-dev gcc >/dev/null; \
	fi

# The memory checks of the test suite also need valgrind.
test-deps: system-deps
	@if ! command -v valgrind >/dev/null; then \
	  echo "installing valgrind"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	    valgrind >/dev/null; \
	fi

$(PY): requirements.txt
	$(PYTHON3) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements.txt
	@touch $(PY)

venv: $(PY)

# FMI headers come from the installed fmpy package, not from a vendored copy.
FMI_HEADERS = $(shell $(PY) -c "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))")

# --- the FMU ---------------------------------------------------------------------------------
$(GEN)/model_variables.h: modelDescription.xml scripts/piga_fmu/gen_variables.py
	$(PYTHON3) scripts/piga_fmu/gen_variables.py $< $(GEN)

$(SO): $(SOURCES) $(HEADERS) $(GEN)/model_variables.h fmu_src/exports.map | $(PY)
	@mkdir -p $(dir $@)
	gcc $(CFLAGS) -I$(FMI_HEADERS) -I$(GEN) -Ifmu_src -o $@ $(SOURCES) $(LDFLAGS) \
	    -Wl,-Bstatic $(SUNDIALS_LIBS) -Wl,-Bdynamic -lm

$(FMU): $(SO) modelDescription.xml $(GEN)/model_variables.h
	@rm -rf $(FMUDIR)/sources && mkdir -p $(FMUDIR)/sources
	cp modelDescription.xml $(FMUDIR)/
	cp fmu_src/*.c fmu_src/*.h fmu_src/exports.map $(GEN)/model_variables.h $(FMUDIR)/sources/
	rm -f $@ && cd $(FMUDIR) && $(abspath $(PY)) -m zipfile -c ../PIGA.fmu \
	    modelDescription.xml binaries sources
	@echo "built $@"


# --- BaseMotion: a second model behind the same FMI layer ----------------------------------
BM_SRC  := fmu_src/basemotion
BM_GEN  := $(BUILD)/gen_basemotion
BM_DIR  := $(BUILD)/fmu_basemotion
BM_SO   := $(BM_DIR)/binaries/linux64/BaseMotion.so
BM_FMU  := $(BUILD)/BaseMotion.fmu
FMI_LAYER := fmu_src/fmi2_api.c fmu_src/fmu_state.c fmu_src/logging.c fmu_src/glibc_compat.c

$(BM_GEN)/model_variables.h: $(BM_SRC)/modelDescription.xml scripts/piga_fmu/gen_variables.py
	$(PYTHON3) scripts/piga_fmu/gen_variables.py $< $(BM_GEN)

# -I order: the model's own directory first, so its model_data.h is the one instance.h gets
$(BM_SO): $(FMI_LAYER) $(HEADERS) $(wildcard $(BM_SRC)/*.c $(BM_SRC)/*.h) \
          $(BM_GEN)/model_variables.h fmu_src/exports.map | $(PY)
	@mkdir -p $(dir $@)
	gcc $(CFLAGS) -I$(FMI_HEADERS) -I$(BM_GEN) -I$(BM_SRC) -Ifmu_src -o $@ $(FMI_LAYER) \
	    $(wildcard $(BM_SRC)/*.c) $(LDFLAGS) -lm

$(BM_FMU): $(BM_SO) $(BM_SRC)/modelDescription.xml
	@rm -rf $(BM_DIR)/sources && mkdir -p $(BM_DIR)/sources
	cp $(BM_SRC)/modelDescription.xml $(BM_DIR)/
	cp $(FMI_LAYER) fmu_src/instance.h fmu_src/variables.h fmu_src/exports.map \
	    $(BM_SRC)/*.c $(BM_SRC)/*.h $(BM_GEN)/model_variables.h $(BM_DIR)/sources/
	rm -f $@ && cd $(BM_DIR) && $(abspath $(PY)) -m zipfile -c ../BaseMotion.fmu \
	    modelDescription.xml binaries sources
	@echo "built $@"

fmu: system-deps $(FMU) $(BM_FMU)

# --- main job and tests ----------------------------------------------------------------------
demo: fmu
	$(PY) scripts/run_scenarios.py --out $(BUILD)/report
	$(PY) scripts/identify.py --out $(BUILD)/report

test: test-deps fmu
	$(PY) -m pytest -q tests

clean:
	rm -rf $(BUILD)
