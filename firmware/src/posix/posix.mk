# firmware/src/posix/posix.mk -- librthsposix.a: the system calls of the target side and
# of the emulated laboratory's processes (the loop's clock, the shared-memory mapping,
# UDP sockets), kept out of the firmware core (librthscore must make none:
# tests/contract/test_core_symbols.py).  Included by the top-level Makefile before
# target.mk and rt.mk, which link it into rths-target and rths-emu.
POSIX_C   := $(wildcard firmware/src/posix/*.c)
POSIX_OBJ := $(POSIX_C:%.c=$(BUILD)/obj/%.o)
POSIX_LIB := $(BUILD)/lib/librthsposix.a

EXTRA_BUILD += $(POSIX_LIB)
build: $(POSIX_LIB)

$(POSIX_LIB): $(POSIX_OBJ)
	@mkdir -p $(@D)
	@rm -f $@
	ar rcs $@ $^

# C unit tests of the hal backends: core + librthsposix (mapping, sockets)
$(BUILD)/tests/firmware/test_hal_%: $(BUILD)/obj/tests/firmware/test_hal_%.o $(FW_SUPPORT_OBJ) $(POSIX_LIB) $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $^ -o $@ $(CMOCKA_LIBS) $(CORE_LIBS)
