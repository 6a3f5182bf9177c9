# tests/fuzz/fuzz.mk -- libFuzzer targets of the firmware core (included by the top-level
# Makefile).  The core is rebuilt with clang + ASan/UBSan + fuzzer coverage into
# build/fuzz/ (separate from the gcc build).
#   make fuzz          every target for FUZZ_SECONDS (default 60) s; new inputs go to
#                      build/fuzz/corpus/<target>/ (not in git; seeds are read too)
#   make fuzz-smoke    every target once over its checked-in seeds (-runs=0)
#   make fuzz-build    just build the targets
# Targets: tests/fuzz/fuzz_<name>.c with seeds in tests/fuzz/corpus/<name>/.  Helpers
# shared by the targets: tests/fuzz/support_*.c.

FUZZ_BUILD    ?= build/fuzz
FUZZ_SECONDS  ?= 60
FUZZ_CC       ?= clang
FUZZ_CXX      ?= clang++
FUZZ_SAN      := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
FUZZ_OPT      := -O1 -g
FUZZ_CFLAGS_CORE := -std=c11 -D_POSIX_C_SOURCE=200809L $(FUZZ_OPT) -Wall -Wextra \
                    -Ifirmware/include -fsanitize=fuzzer-no-link $(FUZZ_SAN) -DRTHS_SANITIZE=1
# la.cpp (Eigen, configuration time only) at -O0: half the clang compile time, and n is small
FUZZ_LA_OPT   ?= -O0 -g
FUZZ_CXXFLAGS_LA := -std=c++17 $(FUZZ_LA_OPT) -fno-exceptions -fno-rtti -fno-threadsafe-statics \
                    -isystem /usr/include/eigen3 -DEIGEN_NO_MALLOC -Ifirmware/include \
                    -fsanitize=fuzzer-no-link $(FUZZ_SAN) -DRTHS_SANITIZE=1
# FUZZ_STRICT=1: known (reported) bugs trap too (see FZ_KNOWN in fuzz_util.h)
FUZZ_STRICT   ?= 0
FUZZ_CFLAGS   := -std=c11 -D_DEFAULT_SOURCE $(FUZZ_OPT) -Wall -Wextra -Werror \
                 -Ifirmware/include -Itests/fuzz -Itests/firmware/support $(FUZZ_SAN) \
                 -DFUZZ_STRICT=$(FUZZ_STRICT)

FUZZ_CORE_C   := $(foreach m,$(CORE_MODULES),$(wildcard firmware/src/$(m)/*.c firmware/src/$(m)/*/*.c))
FUZZ_CORE_CXX := $(wildcard firmware/src/la/*.cpp)
FUZZ_CORE_OBJ := $(FUZZ_CORE_C:%.c=$(FUZZ_BUILD)/obj/%.o) $(FUZZ_CORE_CXX:%.cpp=$(FUZZ_BUILD)/obj/%.o)
FUZZ_SUPPORT_C   := $(wildcard tests/fuzz/support_*.c) tests/firmware/support/blob_build.c \
                    tests/firmware/support/cfg_enc_gen.c \
                    tests/firmware/support/cfg_build.c \
                    tests/firmware/support/fe_frame.c tests/firmware/support/fe_blob.c
FUZZ_SUPPORT_OBJ := $(FUZZ_SUPPORT_C:%.c=$(FUZZ_BUILD)/obj/%.o)
FUZZ_NAMES    := $(patsubst tests/fuzz/fuzz_%.c,%,$(wildcard tests/fuzz/fuzz_*.c))
FUZZ_BINS     := $(FUZZ_NAMES:%=$(FUZZ_BUILD)/bin/fuzz_%)
# inputs up to 16 KiB: big enough for an 8-DOF model with a short record
FUZZ_MAXLEN   ?= 16384

.PHONY: fuzz fuzz-smoke fuzz-build
# keep the objects (they are intermediates of the pattern rules: make would delete them)
.SECONDARY: $(FUZZ_CORE_OBJ) $(FUZZ_SUPPORT_OBJ) $(FUZZ_NAMES:%=$(FUZZ_BUILD)/obj/tests/fuzz/fuzz_%.o)

fuzz-build: $(FUZZ_BINS)

$(FUZZ_BUILD)/obj/firmware/%.o: firmware/%.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS_CORE) -MMD -MP -c $< -o $@


$(FUZZ_BUILD)/obj/firmware/%.o: firmware/%.cpp
	@mkdir -p $(@D)
	$(FUZZ_CXX) $(FUZZ_CXXFLAGS_LA) -MMD -MP -c $< -o $@

$(FUZZ_BUILD)/obj/tests/%.o: tests/%.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link -MMD -MP -c $< -o $@

$(FUZZ_BUILD)/bin/fuzz_%: $(FUZZ_BUILD)/obj/tests/fuzz/fuzz_%.o $(FUZZ_SUPPORT_OBJ) $(FUZZ_CORE_OBJ)
	@mkdir -p $(@D)
	$(FUZZ_CXX) -fsanitize=fuzzer $(FUZZ_SAN) $^ -o $@ -lm

# -runs=0 executes every seed once (and nothing else): any crash or trap fails.
fuzz-smoke: $(FUZZ_BINS)
	@set -e; for t in $(FUZZ_NAMES); do \
	  ASAN_OPTIONS=detect_leaks=0 $(FUZZ_BUILD)/bin/fuzz_$$t -runs=0 -max_len=$(FUZZ_MAXLEN) \
	    tests/fuzz/corpus/$$t > $(FUZZ_BUILD)/smoke_$$t.log 2>&1 \
	    || { echo "fuzz-smoke: $$t FAILED (see $(FUZZ_BUILD)/smoke_$$t.log)"; tail -40 $(FUZZ_BUILD)/smoke_$$t.log; exit 1; }; \
	  echo "fuzz-smoke: $$t ok ($$(grep -o 'INITED.*' $(FUZZ_BUILD)/smoke_$$t.log | head -1))"; \
	done

# new corpus entries are written to the first directory (build/fuzz/corpus/<t>)
fuzz: $(FUZZ_BINS)
	@set -e; for t in $(FUZZ_NAMES); do \
	  mkdir -p $(FUZZ_BUILD)/corpus/$$t; \
	  echo "fuzz: $$t for $(FUZZ_SECONDS) s"; \
	  rc=0; ASAN_OPTIONS=detect_leaks=0 $(FUZZ_BUILD)/bin/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) \
	    -max_len=$(FUZZ_MAXLEN) -print_final_stats=1 -artifact_prefix=$(FUZZ_BUILD)/crash_$$t- \
	    $(FUZZ_BUILD)/corpus/$$t tests/fuzz/corpus/$$t > $(FUZZ_BUILD)/fuzz_$$t.log 2>&1 || rc=$$?; \
	  grep -E '^(#[0-9]+[[:space:]]+DONE|stat::(number_of_executed_units|average_exec_per_sec|new_units_added)|==[0-9]+==ERROR|SUMMARY)' \
	    $(FUZZ_BUILD)/fuzz_$$t.log || true; \
	  if [ $$rc -ne 0 ]; then echo "fuzz: $$t failed (exit $$rc), see $(FUZZ_BUILD)/fuzz_$$t.log"; exit 1; fi; \
	done

-include $(shell find $(FUZZ_BUILD)/obj -name '*.d' 2>/dev/null)
