# tests/fe/fe_elements.mk -- test-only shared library exposing the firmware core's FE
# materials, sections and elements to Python (ctypes) for the point-by-point comparisons
# with OpenSees (tests/fe/test_*_opensees.py).  Not part of the firmware: the core stays a
# static library; this is the same objects, whole-archive, in a .so.
FE_SO := $(BUILD)/lib/librthsfe.so

$(FE_SO): $(CORE_LIB)
	@mkdir -p $(@D)
	$(CC) -shared $(LDFLAGS) -o $@ -Wl,--whole-archive $(CORE_LIB) -Wl,--no-whole-archive $(CORE_LIBS)

build: $(FE_SO)
