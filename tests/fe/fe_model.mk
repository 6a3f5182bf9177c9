# tests/fe/fe_model.mk -- test-only shared library: the firmware core + tests/fe/fe_capi.c
# (a record-by-record builder and runner of FE models) for the Python comparisons with
# OpenSees (tests/fe/test_fe_*.py, tests/bench/bench_fe_opensees.py).  Not firmware.
FE_MODEL_SO := $(BUILD)/lib/librthsfemodel.so

$(BUILD)/obj/tests/fe/fe_capi.o: tests/fe/fe_capi.c $(FLAGS_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_TEST) -MMD -MP -c $< -o $@

$(FE_MODEL_SO): $(BUILD)/obj/tests/fe/fe_capi.o $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) -shared $(LDFLAGS) -o $@ $< -Wl,--whole-archive $(CORE_LIB) -Wl,--no-whole-archive $(CORE_LIBS)

build: $(FE_MODEL_SO)
