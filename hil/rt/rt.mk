# hil/rt/rt.mk -- rths-emu, the emulated laboratory as a real-time process (peer of
# rths-target's shm backend).  Included by the top-level Makefile; built by `make build`.
RT_C    := $(wildcard hil/rt/*.c)
RT_OBJ  := $(RT_C:%.c=$(BUILD)/obj/%.o)
RTHS_EMU := $(BUILD)/bin/rths-emu

EXTRA_BUILD += $(RTHS_EMU)
build: $(RTHS_EMU)
.PHONY: emu-rt
emu-rt: $(RTHS_EMU)

# the lab (librthssil: rths_lab.h), the emulator, librthsposix (shm mapping, sockets, clock)
# and the core's hal backends: no LCM, no link layer (tests/contract/test_floor_plan.py)
$(RTHS_EMU): $(RT_OBJ) $(SIL_LIB) $(EMU_LIB) $(POSIX_LIB) $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $^ -o $@ $(CVODE_LIBS) $(CORE_LIBS)
