# RTHS controller -- the one entry point.
#   make setup   install what the project needs (idempotent, quick when done)
#   make test    every suite (+ an ASan/UBSan build of the C tests); last line "N passed, N failed"
#   make demo    a full RTHS on the emulator
#   make bench   benchmarks -> docs/benchmarks.md
# Sources are discovered by folder: a new .c file in a module folder, or a new
# tests/<suite>/test_*.c file, is built without editing this file.

SHELL  := /bin/bash
BUILD  ?= build
SAN    ?= 0
VENV   := .venv
PY     := $(VENV)/bin/python
CC     := gcc
CXX    := g++

# ---- warnings (one visible block; the core is stricter than tests) -------------------
CORE_WARN := -Wall -Wextra -Werror -Wpedantic -Wundef -Wshadow -Wvla \
             -Wmissing-prototypes -Wstrict-prototypes -Wpointer-arith -Wdouble-promotion
LA_WARN   := -Wall -Wextra -Werror -Wundef -Wshadow # la.cpp is configuration-time code: built without -march=native (gcc 12 warns in avx512 intrinsics)
TEST_WARN := -Wall -Wextra -Werror -Wno-unused-parameter -Wno-missing-field-initializers
HIL_WARN  := -Wall -Wextra -Werror -Wundef -Wshadow -Wvla -Wmissing-prototypes

# ---- flags ---------------------------------------------------------------------------
OPT       ?= -O2 -march=native -fPIC
CSTD      := -std=c11 -D_POSIX_C_SOURCE=200809L
INC       := -Ifirmware/include -Ihil/include
ifeq ($(SAN),1)
SANFLAGS  := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -DRTHS_SANITIZE=1
OPT       := -O1 -g -fPIC
endif
CFLAGS_CORE := $(CSTD) $(OPT) -g $(CORE_WARN) $(INC) $(SANFLAGS) $(EXTRA_CFLAGS)
# la.cpp: never NDEBUG (it would disable EIGEN_NO_MALLOC); Eigen via -isystem (gcc 12 warns inside it)
CXXFLAGS_LA := -std=c++17 $(filter-out -march=native,$(OPT)) -g -fno-exceptions -fno-rtti -fno-threadsafe-statics \
               -isystem /usr/include/eigen3 -DEIGEN_NO_MALLOC $(LA_WARN) $(INC) $(SANFLAGS) $(EXTRA_CFLAGS)
CFLAGS_TEST := $(CSTD) -D_DEFAULT_SOURCE $(OPT) -g $(TEST_WARN) $(INC) -Itests/firmware/support $(SANFLAGS) \
               -DSCHEMA_WALK_FILE='"$(CURDIR)/build/schema_walk.bin"' $(EXTRA_CFLAGS)
CFLAGS_HIL  := $(CSTD) -D_DEFAULT_SOURCE $(OPT) -g $(HIL_WARN) $(INC) $(SANFLAGS) $(EXTRA_CFLAGS)
LDFLAGS     := $(SANFLAGS)
CORE_LIBS   := -lstdc++ -lm
CVODE_LIBS  := -lsundials_cvode -lsundials_nvecserial -lsundials_sunlinsoldense -lsundials_sunmatrixdense -lm
CMOCKA_LIBS := -lcmocka

# objects are rebuilt when the flags change (one stamp per flag set)
FLAGS_STAMP := $(BUILD)/.flags-$(shell echo '$(CFLAGS_CORE) $(CXXFLAGS_LA) $(CFLAGS_TEST) $(CFLAGS_HIL)' | md5sum | cut -c1-12)

# ---- the configuration schema: generated code (committed; `make test` checks it) -------
SCHEMA_OUT := firmware/include/rths/cfg_gen.h firmware/src/cfg/cfg_gen.c \
              firmware/include/rths/telem_gen.h host/rths/_schema.py \
              tests/firmware/support/cfg_enc_gen.h tests/firmware/support/cfg_enc_gen.c \
              docs/test-description.md
$(SCHEMA_OUT) &: firmware/schema/records.toml firmware/schema/gen.py firmware/include/rths/limits.h
	python3 firmware/schema/gen.py --touch

.PHONY: schema
schema: $(SCHEMA_OUT)

# ---- sources -------------------------------------------------------------------------
CORE_MODULES := base cfg la model integrator control safety exec hal
# a module may have sub-folders one level deep (model/fe, model/mat, ...)
CORE_C   := $(foreach m,$(CORE_MODULES),$(wildcard firmware/src/$(m)/*.c firmware/src/$(m)/*/*.c))
CORE_CXX := $(wildcard firmware/src/la/*.cpp firmware/src/la/*/*.cpp)
CORE_OBJ := $(CORE_C:%.c=$(BUILD)/obj/%.o) $(CORE_CXX:%.cpp=$(BUILD)/obj/%.o)
CORE_LIB := $(BUILD)/lib/librthscore.a

EMU_C    := $(wildcard hil/emu/*.c)
EMU_OBJ  := $(EMU_C:%.c=$(BUILD)/obj/%.o)
EMU_LIB  := $(BUILD)/lib/librthsemu.a

# lockstep SIL runner: static lib + shared lib (ctypes C API) + rths-sil CLI
SIL_C    := $(filter-out hil/sil/rths_sil_main.c,$(wildcard hil/sil/*.c))
SIL_OBJ  := $(SIL_C:%.c=$(BUILD)/obj/%.o)
SIL_LIB  := $(BUILD)/lib/librthssil.a
SIL_SO   := $(BUILD)/lib/librthssil.so
SIL_BIN  := $(BUILD)/bin/rths-sil
ifneq ($(wildcard hil/include/rths_emu/emu.h),)
SIL_ALL  := $(SIL_LIB) $(SIL_SO) $(SIL_BIN)
SIL_DEP  := $(SIL_LIB)
endif

FW_SUPPORT_C := $(wildcard tests/firmware/support/*.c)
FW_SUPPORT_OBJ := $(FW_SUPPORT_C:%.c=$(BUILD)/obj/%.o)
FW_TESTS  := $(patsubst tests/firmware/%.c,$(BUILD)/tests/firmware/%,$(wildcard tests/firmware/test_*.c))
HIL_TESTS := $(patsubst tests/hil/%.c,$(BUILD)/tests/hil/%,$(wildcard tests/hil/test_*.c))
BENCHES   := $(patsubst tests/bench/%.c,$(BUILD)/bench/%,$(wildcard tests/bench/bench_*.c))

.PHONY: all setup build core tests benches fw-tests hil-tests test test-c test-asan sizes demo bench soak clean
all: build

setup:
	@bash tests/scripts/setup.sh

build: $(CORE_LIB) $(EMU_LIB) $(SIL_ALL) tests benches $(EXTRA_BUILD)

core: $(CORE_LIB)

# the schema corpus replayed by tests/firmware/test_schema_walk.c (generated, not in git)
SCHEMA_WALK := build/schema_walk.bin
tests: $(FW_TESTS) $(HIL_TESTS) $(SCHEMA_WALK)

$(SCHEMA_WALK): host/rths/_schema.py host/rths/schema_walk.py tests/scripts/schema_walk.py firmware/include/rths/status.h
	@python3 tests/scripts/schema_walk.py $@

$(BUILD)/obj/firmware/%.o: firmware/%.c $(FLAGS_STAMP) | $(SCHEMA_OUT)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_CORE) -MMD -MP -c $< -o $@

$(BUILD)/obj/firmware/%.o: firmware/%.cpp $(FLAGS_STAMP)
	@mkdir -p $(@D)
	$(CXX) $(CXXFLAGS_LA) -MMD -MP -c $< -o $@

$(BUILD)/obj/hil/%.o: hil/%.c $(FLAGS_STAMP) | $(SCHEMA_OUT)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_HIL) -MMD -MP -c $< -o $@

$(BUILD)/obj/tests/%.o: tests/%.c $(FLAGS_STAMP) | $(SCHEMA_OUT)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_TEST) -MMD -MP -c $< -o $@

$(FLAGS_STAMP):
	@mkdir -p $(@D)
	@rm -f $(BUILD)/.flags-*
	@touch $@

$(CORE_LIB): $(CORE_OBJ)
	@mkdir -p $(@D)
	@rm -f $@
	ar rcs $@ $^

$(EMU_LIB): $(EMU_OBJ)
	@mkdir -p $(@D)
	@rm -f $@
	ar rcs $@ $^

$(SIL_LIB): $(SIL_OBJ)
	@mkdir -p $(@D)
	@rm -f $@
	ar rcs $@ $^

$(SIL_SO): $(SIL_OBJ) $(EMU_LIB) $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) -shared $(LDFLAGS) -o $@ $(SIL_OBJ) -Wl,--whole-archive $(EMU_LIB) $(CORE_LIB) -Wl,--no-whole-archive $(CVODE_LIBS) $(CORE_LIBS)

$(SIL_BIN): $(BUILD)/obj/hil/sil/rths_sil_main.o $(SIL_LIB) $(EMU_LIB) $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $^ -o $@ $(CVODE_LIBS) $(CORE_LIBS)

$(BUILD)/tests/firmware/%: $(BUILD)/obj/tests/firmware/%.o $(FW_SUPPORT_OBJ) $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $^ -o $@ $(CMOCKA_LIBS) $(CORE_LIBS)

$(BUILD)/tests/hil/%: $(BUILD)/obj/tests/hil/%.o $(FW_SUPPORT_OBJ) $(SIL_DEP) $(EMU_LIB) $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $^ -o $@ $(CMOCKA_LIBS) $(CVODE_LIBS) $(CORE_LIBS)

# benchmarks: tests/bench/bench_*.c, linked like HIL tests (core + emu + CVODE), -O2 -march=native
benches: $(BENCHES)

$(BUILD)/bench/%: $(BUILD)/obj/tests/bench/%.o $(FW_SUPPORT_OBJ) $(SIL_DEP) $(EMU_LIB) $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $^ -o $@ $(CVODE_LIBS) $(CORE_LIBS)

sizes: $(BUILD)/tools/sizes
	@$(BUILD)/tools/sizes
	@echo "static data of the core library by object (bss over 64 KiB; la: Eigen's fixed-capacity solvers):"
	@size $(CORE_LIB) | awk 'NR > 1 && $$3 > 65536 {printf "  %-40s %12d B %9.3f MiB\n", $$6, $$3, $$3 / 1048576}'
	@size $(CORE_LIB) | awk 'NR > 1 {t += $$3} END {printf "  %-40s %12d B %9.3f MiB (a process adds its context: rths-target one static rths_exec)\n", "total static data of the core library", t, t / 1048576}'

$(BUILD)/tools/sizes: firmware/target/sizes.c $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_TEST) $^ -o $@ $(CORE_LIBS)

# ---- test: setup, normal build, sanitizer build, every suite, one closing line --------
test: setup
	@$(MAKE) --no-print-directory -j2 build sizes
	@$(MAKE) --no-print-directory -j2 BUILD=build/asan SAN=1 tests
	@$(PY) tests/scripts/run_tests.py --c-tests build/tests build/asan/tests --pytest tests

test-c:
	@$(MAKE) --no-print-directory -j2 build
	@$(PY) tests/scripts/run_tests.py --c-tests build/tests

demo: setup
	@bash tests/scripts/demo.sh

bench: setup
	@$(MAKE) --no-print-directory -j2 build
	@bash tests/scripts/bench.sh

soak: setup
	@bash tests/scripts/soak.sh

clean:
	rm -rf build

include firmware/src/posix/posix.mk
include firmware/target/target.mk
include firmware/msg/java.mk
include deploy/deploy.mk
include hil/rt/rt.mk
include tests/fe/fe_elements.mk
include tests/fe/fe_model.mk

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
include tests/fuzz/fuzz.mk
