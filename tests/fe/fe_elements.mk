# tests/fe/fe_elements.mk -- test-only shared library exposing the firmware core's FE
# materials, sections and elements to Python (ctypes) for the point-by-point comparisons
# with OpenSees (tests/fe/test_*_opensees.py).  Not part of the firmware: the core stays a
# static library; this is the same objects, whole-archive, in a .so.
FE_SO := $(BUILD)/lib/librthsfe.so

$(FE_SO): $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) -shared $(LDFLAGS) -o $@ -Wl,--whole-archive $(CORE_LIB) -Wl,--no-whole-archive $(CORE_LIBS)

build: $(FE_SO)

# per-call cost of materials and elements (indicative; run on a quiet machine)
FE_BENCH := $(BUILD)/bench/bench_fe_elements
$(FE_BENCH): tests/fe/bench_fe_elements.c $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_TEST) $< $(CORE_LIB) -o $@ $(CORE_LIBS)

build: $(FE_BENCH)
