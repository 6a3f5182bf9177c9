# firmware/target/target.mk -- the LCM wire and rths-target (included by the top-level
# Makefile).  Everything here is built by `make build`:
#   build/gen/c, build/gen/python   lcm-gen output for firmware/msg/*.lcm (file foo.lcm
#                                   must declare struct foo in package rths_lcm)
#   $(BUILD)/lib/librthslink.a      hand-checked decoders, chunk reassembly,
#                                   message authentication (link_auth.c, libsodium)
#                                   + the generated encoders (no LCM runtime needed)
#   $(BUILD)/bin/rths-target        the target application, liblcm/glib linked statically;
#                                   librthsposix (clock, shm mapping, sockets: posix.mk) and
#                                   the emulated laboratory for --io emu: (librthssil's
#                                   rths_lab, librthsemu, SUNDIALS linked statically: no
#                                   run-time dependency on the SUNDIALS packages)
#   tests/firmware/test_link_*.c    linked with librthslink.a as well

LCM_SP     := $(shell $(PY) -c "import lcm,os;print(os.path.dirname(os.path.dirname(lcm.__file__)))" 2>/dev/null)
LCM_GEN    := $(LCM_SP)/bin/lcm-gen
LCM_CFLAGS := -isystem $(LCM_SP)/include
LCM_LIBS   := $(LCM_SP)/lib/liblcm.a -Wl,-Bstatic -lglib-2.0 -lpcre2-8 -Wl,-Bdynamic -lpthread -lm
# libsodium (Debian libsodium-dev): HMAC-SHA256 of state-changing messages (link_auth.c)
SODIUM_LIBS := -lsodium

GEN        := build/gen
MSG_LCM    := $(wildcard firmware/msg/*.lcm)
GEN_C      := $(patsubst firmware/msg/%.lcm,$(GEN)/c/rths_lcm_%.c,$(MSG_LCM))
GEN_STAMP  := $(GEN)/.stamp
GEN_OBJ    := $(GEN_C:$(GEN)/c/%.c=$(BUILD)/obj/gen/%.o)
GEN_INC    := -I$(GEN)/c $(LCM_CFLAGS)

LINK_C     := $(wildcard firmware/src/link/*.c)
LINK_OBJ   := $(LINK_C:%.c=$(BUILD)/obj/%.o)
LINK_LIB   := $(BUILD)/lib/librthslink.a

TARGET_C   := $(filter-out firmware/target/sizes.c,$(wildcard firmware/target/*.c))
TARGET_OBJ := $(TARGET_C:%.c=$(BUILD)/obj/%.o)
RTHS_TARGET := $(BUILD)/bin/rths-target
# heap_count.c: every heap call of the statically linked code is counted (status.heap_calls)
HEAP_WRAP  := $(foreach f,malloc calloc realloc free posix_memalign,-Wl,--wrap=$(f))

# generated code is not ours to keep warning-clean under the core's -Wpedantic set
GEN_WARN   := -Wall -Werror -Wno-unused-parameter

EXTRA_BUILD += $(GEN_STAMP) $(RTHS_TARGET)
build: $(EXTRA_BUILD)
.PHONY: target gen
target: $(RTHS_TARGET)
gen: $(GEN_STAMP)

$(GEN_STAMP): $(MSG_LCM)
	@test -x $(LCM_GEN) || { echo "lcm-gen not found (make setup: lcm wheel in $(VENV))" >&2; exit 1; }
	@rm -rf $(GEN)/c $(GEN)/python
	@mkdir -p $(GEN)/c $(GEN)/python
	$(LCM_GEN) -c --c-no-pubsub --c-cpath $(GEN)/c --c-hpath $(GEN)/c -p --ppath $(GEN)/python $(MSG_LCM)
	@touch $@

$(GEN_C): $(GEN_STAMP)

$(BUILD)/obj/gen/%.o: $(GEN)/c/%.c $(GEN_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(OPT) -g $(GEN_WARN) $(GEN_INC) $(SANFLAGS) -c $< -o $@

$(BUILD)/obj/firmware/src/link/%.o: firmware/src/link/%.c | $(GEN_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_CORE) $(GEN_INC) -MMD -MP -c $< -o $@

$(LINK_LIB): $(LINK_OBJ) $(GEN_OBJ)
	@mkdir -p $(@D)
	@rm -f $@
	ar rcs $@ $^

$(BUILD)/obj/firmware/target/%.o: firmware/target/%.c | $(GEN_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_CORE) -D_GNU_SOURCE $(GEN_INC) -MMD -MP -c $< -o $@

CVODE_STATIC := -Wl,-Bstatic -lsundials_cvode -lsundials_nvecserial -lsundials_sunlinsoldense \
                -lsundials_sunmatrixdense -Wl,-Bdynamic
$(RTHS_TARGET): $(TARGET_OBJ) $(LINK_LIB) $(POSIX_LIB) $(SIL_LIB) $(EMU_LIB) $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $(HEAP_WRAP) $^ -o $@ $(LCM_LIBS) $(SODIUM_LIBS) $(CVODE_STATIC) $(CORE_LIBS)

# C unit tests of the link layer: same as other firmware tests plus librthslink
$(BUILD)/obj/tests/firmware/test_link_%.o: tests/firmware/test_link_%.c | $(GEN_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_TEST) $(GEN_INC) -MMD -MP -c $< -o $@

$(BUILD)/tests/firmware/test_link_%: $(BUILD)/obj/tests/firmware/test_link_%.o $(FW_SUPPORT_OBJ) $(LINK_LIB) $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $^ -o $@ $(CMOCKA_LIBS) $(SODIUM_LIBS) $(CORE_LIBS)
