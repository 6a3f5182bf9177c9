# deploy/deploy.mk -- version, packages and the target image (included by the top-level
# Makefile; docs/target-pc.md).
#   make deb     build/pkg/deb/rths-target_<version>_amd64.deb   (debian/, debhelper; lintian)
#   make wheel   build/pkg/wheel/rths-<version>-py3-none-linux_x86_64.whl (host/ + librthssil.so)
#   make image   build/image/rths-target-<version>.img            (bootable disk, deploy/image.sh)
#   make image-tree  the image's root tree only (what `make test` checks, tests/deploy/)
#   make image-boot  make image, then boot it in qemu (deploy/boot-test.sh; qemu-system-x86, ovmf)
# Packages are built from their own build tree, build/pkg/build, with Debian's portable
# flags (no -march=native: the binary runs on any x86-64 PC) and hardening.

RTHS_VERSION  := $(shell deploy/version.sh --deb)
RTHS_PEP440   := $(shell deploy/version.sh --pep440)
VERSION_H     := $(BUILD)/gen/version/rths_version.h

# the version header is rewritten only when the version changes (git describe)
$(VERSION_H): FORCE
	@mkdir -p $(@D)
	@printf '#define RTHS_VERSION "%s"\n' '$(RTHS_VERSION)' > $@.tmp
	@cmp -s $@.tmp $@ && rm -f $@.tmp || mv $@.tmp $@

$(BUILD)/obj/firmware/target/target_version.o: $(VERSION_H)
$(BUILD)/obj/firmware/target/target_version.o: CFLAGS_CORE += -I$(BUILD)/gen/version

.PHONY: FORCE deb wheel image image-tree image-boot pkg-build
FORCE:

PKG        := build/pkg
PKG_BUILD  := $(PKG)/build
# Debian's default build flags (dpkg-buildflags, hardening=+all) instead of -O2 -march=native
PKG_OPT    := -O2 -fPIC -fstack-protector-strong -fstack-clash-protection -fcf-protection -D_FORTIFY_SOURCE=2
PKG_LDFLAGS := -Wl,-z,relro -Wl,-z,now
# the wheel's librthssil.so carries SUNDIALS (Debian's libsundials-dev static archives are
# position-independent) with its symbols hidden: it needs nothing but libc/libm/libstdc++
SUNDIALS_A := libsundials_cvode.a:libsundials_nvecserial.a:libsundials_sunlinsoldense.a:libsundials_sunmatrixdense.a
PKG_CVODE  := -Wl,--exclude-libs,$(SUNDIALS_A) -Wl,-Bstatic -lsundials_cvode -lsundials_nvecserial \
              -lsundials_sunlinsoldense -lsundials_sunmatrixdense -Wl,-Bdynamic -lm
PKG_MAKE   = $(MAKE) --no-print-directory -j2 BUILD=$(PKG_BUILD) OPT='$(PKG_OPT)' LDFLAGS='$(PKG_LDFLAGS)' \
             CVODE_LIBS='$(PKG_CVODE)'

pkg-build:
	@$(PKG_MAKE) $(PKG_BUILD)/bin/rths-target $(PKG_BUILD)/lib/librthssil.so

deb: pkg-build
	@bash deploy/build-deb.sh $(PKG_BUILD) $(PKG)/deb '$(RTHS_VERSION)'

wheel: pkg-build
	@bash deploy/build-wheel.sh $(PKG_BUILD) $(PKG)/wheel '$(RTHS_PEP440)'

image-tree: deb
	@bash deploy/image.sh --tree-only $(PKG)/deb build/image '$(RTHS_VERSION)'

image: deb
	@bash deploy/image.sh $(PKG)/deb build/image '$(RTHS_VERSION)'

image-boot: image
	@bash deploy/boot-test.sh build/image/rths-target-$(RTHS_VERSION).img
