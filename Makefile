# MAVRIC-C: one Makefile for the program, its tests and its benchmarks.
#
#   make            build build/mavric (DRIVER=sim CAMERA=sim by default)
#   make run        install what is missing, build, run the demo on the simulator
#   make test       install what is missing, build, run the whole CMocka suite
#   make asan       the same suite built with -fsanitize=address,undefined
#   make bench      benchmarks, one JSON object per line on stdout
#   make soak       the servo loop for 100,000 steps: memory, fds and threads flat
#   make fuzz       libFuzzer targets (clang) for every reader, 10^6 runs each (tests/fuzz/fuzz.mk)
#
# Each module src/M may have src/M/module.mk, which can set:
#   M_SRCS        its sources (default: every .c and .cpp in src/M)
#   M_TEST_LIBS   the modules its tests link, dependants first (default: M common)
#   test_X_LDFLAGS extra link flags for the test binary test_X (e.g. more --wrap)
#   test_X_OBJS   extra objects test_X links (built first), e.g. a backend not selected
# Tests live in tests/M/test_*.c, one binary each; benchmarks in bench/M/bench_*.c(pp).

BUILD   ?= build
DRIVER  ?= sim
CAMERA  ?= sim
CC      ?= gcc
CXX     ?= g++
SAN     ?=

# ---- cross build for arm64 (aarch64: Raspberry Pi 4/5, Jetson, ...) -------
#   make ARCH=arm64        build-arm64/, with aarch64-linux-gnu-gcc against the
#                          sysroot tools/make-arm64-sysroot.sh makes (Debian 12's
#                          arm64 -dev packages, in a folder of their own)
#   make test-arm64        that build's suite under qemu-aarch64-static
#   make test-arm64-quick  the same without tests/app (a shorter check)
#   make test-arm64-kernels  the NEON kernels' tests alone (CI runs these when
#                          the sysroot is there; README "On a robot's onboard computer")
# CROSS=aarch64-linux-gnu- does the same; SYSROOT= names another tree. lcm-gen
# and javac run on the host: what they write is the same for every CPU.
ifeq ($(ARCH),arm64)
CROSS   ?= aarch64-linux-gnu-
endif
ifneq ($(CROSS),)
SYSROOT ?= /var/cache/mavric-arm64-sysroot
TRIPLET := $(patsubst %-,%,$(notdir $(CROSS)))
ifeq ($(BUILD),build)
BUILD   := build-arm64
endif
CC      := $(CROSS)gcc
CXX     := $(CROSS)g++
AR      := $(CROSS)ar
CFLAGS  += --sysroot=$(SYSROOT)
CXXFLAGS += --sysroot=$(SYSROOT)
LDFLAGS += --sysroot=$(SYSROOT)
# In the command itself: make 4.3 does not export variables to $(shell).
# The sysroot's /usr/include is a system directory (-I of it would break
# libstdc++'s #include_next), as /usr/include is natively.
PKG_CONFIG := PKG_CONFIG_SYSROOT_DIR=$(SYSROOT) \
  PKG_CONFIG_LIBDIR=$(SYSROOT)/usr/lib/$(TRIPLET)/pkgconfig:$(SYSROOT)/usr/share/pkgconfig \
  PKG_CONFIG_SYSTEM_INCLUDE_PATH=$(SYSROOT)/usr/include \
  PKG_CONFIG_SYSTEM_LIBRARY_PATH=$(SYSROOT)/usr/lib/$(TRIPLET):$(SYSROOT)/usr/lib pkg-config
# A clean clone makes the tree on its first cross build.
$(BUILD)/gen/.lcm-stamp: | $(SYSROOT)/.mavric-sysroot
$(SYSROOT)/.mavric-sysroot:
	tools/make-arm64-sysroot.sh $(SYSROOT)
endif
SYSROOT ?= /var/cache/mavric-arm64-sysroot
PKG_CONFIG ?= pkg-config
# The same bits on every CPU where our code decides: no multiply-add fused
# unless the source says so. C at -std=c11 keeps contraction off already, C++
# does not, and Eigen's NEON packets fuse whenever __ARM_FEATURE_FMA is set.
# x86-64's baseline has no FMA: there the objects come out the same.
CFLAGS   += -ffp-contract=off
CXXFLAGS += -ffp-contract=off
ifneq ($(filter aarch64%,$(shell $(CC) -dumpmachine 2>/dev/null)),)
CXXFLAGS += -U__ARM_FEATURE_FMA
endif
# Without binfmt_misc the kernel cannot start an aarch64 binary: the runner
# does, for the test binaries and the mavric they start (QEMU_LD_PREFIX: the
# emulated loader and libraries come from the sysroot).
# test-arm64-quick leaves out tests/app, whose tests run the whole program
# (under emulation they take most of the time).
ARM64_TESTS = $(patsubst $(BUILD)/%,build-arm64/%,$(TEST_BINS))
# test-arm64-kernels: only what has NEON code (LK's kernels and the KSG batch
# path against the scalar one), a few minutes with its cross build: what CI
# runs when the sysroot is there (.ci/run).
ARM64_KERNEL_TESTS = build-arm64/tests/track/test_lk_kernels build-arm64/tests/track/test_lk \
  build-arm64/tests/mi/test_ksg
.PHONY: test-arm64 test-arm64-quick test-arm64-kernels
test-arm64 test-arm64-quick: deps
	@tools/make-arm64-sysroot.sh $(SYSROOT)
	@$(MAKE) --no-print-directory ARCH=arm64 SYSROOT=$(SYSROOT) tests
	@QEMU_LD_PREFIX=$(SYSROOT) MV_TEST_RUNNER=qemu-aarch64-static tools/run-tests.sh build-arm64 \
	  $(if $(filter test-arm64-quick,$@),$(filter-out build-arm64/tests/app/%,$(ARM64_TESTS)),$(ARM64_TESTS))
test-arm64-kernels: deps
	@tools/make-arm64-sysroot.sh $(SYSROOT)
	@$(MAKE) --no-print-directory ARCH=arm64 SYSROOT=$(SYSROOT) $(ARM64_KERNEL_TESTS)
	@QEMU_LD_PREFIX=$(SYSROOT) MV_TEST_RUNNER=qemu-aarch64-static tools/run-tests.sh build-arm64 $(ARM64_KERNEL_TESTS)

PKGS      := lcm ode osmesa opencv4 eigen3 libserialport cmocka inih glib-2.0 libpng libjpeg
# Library headers are system headers: their warnings are not ours to fix.
# OpenNI2's are asked for on their own, so that a machine without them still
# builds everything but the openni2 backend and its tests.
PKG_CFLAGS = $(patsubst -I%,-isystem %,$(shell $(PKG_CONFIG) --cflags $(PKGS) 2>/dev/null) \
               $(shell $(PKG_CONFIG) --cflags libopenni2 2>/dev/null))
# OpenCV: only the modules the shim, the OpenCV camera and the benchmarks use.
# --as-needed: a binary depends on a library only if it uses it, so that the
# program without CAMERA=opencv loads no videoio/imgcodecs (see "Memory" in
# README.md: they took ~60 MB resident at start-up).
OPENCV_LIBS := -lopencv_videoio -lopencv_imgcodecs -lopencv_video -lopencv_imgproc -lopencv_core
# OSMesa is not linked: src/sim_ode/sim_gl_load.c loads it (dlopen) when the
# simulator first renders, so that what never renders does not load LLVM.
PKG_LIBS   = $(shell $(PKG_CONFIG) --libs lcm ode libserialport inih libpng libjpeg 2>/dev/null) $(OPENCV_LIBS) -ldl
LDFLAGS   += -Wl,--as-needed
TEST_LIBS_SYS = $(shell $(PKG_CONFIG) --libs cmocka 2>/dev/null)
# OpenNI2's library only where its backend is the camera; its headers are
# always on the path, since the backend's tests build it in every build.
ifeq ($(CAMERA),openni2)
PKG_LIBS  += $(shell $(PKG_CONFIG) --libs libopenni2 2>/dev/null)
endif

WARN      := -Wall -Wextra -Wno-unused-parameter
ifeq ($(CI),true)
WARN      += -Werror
endif
OPT       ?= -O2
CPPFLAGS  += -Isrc -I$(BUILD)/gen -DMV_DRIVER_$(DRIVER) -DMV_CAMERA_$(CAMERA) -D_GNU_SOURCE
CFLAGS    += -std=c11 $(OPT) -g $(WARN) $(SAN) $(PKG_CFLAGS)
CXXFLAGS  += -std=c++17 $(OPT) -g $(WARN) $(SAN) $(PKG_CFLAGS) -fno-exceptions
LDFLAGS   += $(SAN)
LDLIBS    += $(PKG_LIBS) -lstdc++ -lm -lpthread

# Link order: a module comes before the modules it uses.
MODULES := app eval control drivers recog servo mi track sim_ode lcmtypes common

include $(wildcard src/*/module.mk)

# ---- generated LCM types ---------------------------------------------------
LCM_DEFS    := $(wildcard lcmtypes/*.lcm)
LCM_STAMP   := $(BUILD)/gen/.lcm-stamp
lcmtypes_SRCS = $(wildcard $(BUILD)/gen/mavric/*.c)

$(LCM_STAMP): $(LCM_DEFS)
	@rm -rf $(BUILD)/gen/mavric $(BUILD)/gen/java $(BUILD)/gen/python
	@mkdir -p $(BUILD)/gen/mavric $(BUILD)/gen/java $(BUILD)/gen/python
	cd $(BUILD)/gen && lcm-gen -c --c-cpath mavric --c-hpath mavric --cinclude mavric $(abspath $(LCM_DEFS))
	cd $(BUILD)/gen && lcm-gen -j --jpath java -p --ppath python $(abspath $(LCM_DEFS))
	@touch $@

# The Java classes, for lcm-spy (tools/lcm-spy) and any JVM tool reading logs.
LCM_JAR ?= /usr/share/java/lcm.jar
$(BUILD)/mavric_types.jar: $(LCM_STAMP)
	@rm -rf $(BUILD)/gen/java-classes && mkdir -p $(BUILD)/gen/java-classes
	javac -nowarn -encoding UTF-8 -cp $(LCM_JAR) -d $(BUILD)/gen/java-classes $$(find $(BUILD)/gen/java -name '*.java')
	jar cf $@ -C $(BUILD)/gen/java-classes .

$(BUILD)/lib/libmv_lcmtypes.a: $(LCM_STAMP)
	@mkdir -p $(@D) $(BUILD)/obj/gen
	@rm -f $@
	@for f in $(BUILD)/gen/mavric/*.c; do \
	  o=$(BUILD)/obj/gen/$$(basename $$f .c).o; \
	  $(CC) $(CPPFLAGS) $(CFLAGS) -Wno-error -c $$f -o $$o || exit 1; \
	done
	$(AR) rcs $@ $(BUILD)/obj/gen/*.o

# ---- modules ---------------------------------------------------------------
SRC_MODULES := $(filter-out lcmtypes,$(MODULES))

define module_rules
$(1)_SRCS ?= $$(wildcard src/$(1)/*.c src/$(1)/*.cpp)
$(1)_TEST_LIBS ?= $(1) common
$(1)_OBJS := $$(patsubst %,$$(BUILD)/obj/%.o,$$($(1)_SRCS))
$$(BUILD)/lib/libmv_$(1).a: $$($(1)_OBJS)
	@mkdir -p $$(@D)
	@rm -f $$@
	$$(AR) rcs $$@ $$^
endef
$(foreach m,$(SRC_MODULES),$(eval $(call module_rules,$(m))))

ALL_LIBS := $(foreach m,$(MODULES),$(BUILD)/lib/libmv_$(m).a)

$(BUILD)/obj/%.c.o: %.c $(LCM_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -MMD -MP -c $< -o $@

$(BUILD)/obj/tests/%.c.o: tests/%.c $(LCM_STAMP)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -Itests/support $(CFLAGS) -MMD -MP -c $< -o $@

$(BUILD)/obj/%.cpp.o: %.cpp $(LCM_STAMP)
	@mkdir -p $(@D)
	$(CXX) $(CPPFLAGS) $(CXXFLAGS) -MMD -MP -c $< -o $@

# ---- the program -----------------------------------------------------------
# The app's objects are linked directly (not from its archive) so that every
# command registered with MV_COMMAND is in the binary.
$(BUILD)/mavric: $(app_OBJS) $(ALL_LIBS)
	$(CC) $(LDFLAGS) -o $@ $(app_OBJS) -Wl,--start-group $(ALL_LIBS) -Wl,--end-group $(LDLIBS)

# ---- tests -----------------------------------------------------------------
# Every test binary links the malloc counter (tests/support) through --wrap.
WRAP        := -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc -Wl,--wrap=free
SUPPORT_OBJS = $(patsubst %,$(BUILD)/obj/%.o,$(wildcard tests/support/*.c))
TEST_SRCS   := $(wildcard tests/*/test_*.c)
TEST_BINS   := $(patsubst tests/%.c,$(BUILD)/tests/%,$(TEST_SRCS))
test_module  = $(firstword $(subst /, ,$(patsubst $(BUILD)/tests/%,%,$(1))))
test_libs    = $(foreach m,$($(call test_module,$(1))_TEST_LIBS),$(BUILD)/lib/libmv_$(m).a)

# Fuzz targets, their corpus replays (added to TEST_BINS) and make fuzz.
include tests/fuzz/fuzz.mk

.SECONDARY:
.SECONDEXPANSION:
$(BUILD)/tests/%: $(BUILD)/obj/tests/%.c.o $$(SUPPORT_OBJS) $$($$(notdir $$@)_OBJS) $$(call test_libs,$$@)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $(WRAP) $($(notdir $@)_LDFLAGS) -o $@ $< $($(notdir $@)_OBJS) $(SUPPORT_OBJS) -Wl,--start-group $(call test_libs,$@) -Wl,--end-group $(LDLIBS) $(TEST_LIBS_SYS)

# ---- benchmarks ------------------------------------------------------------
# bench/M/bench_*.c(pp) links the same modules as M's tests.
BENCH_SRCS  := $(wildcard bench/*/bench_*.c bench/*/bench_*.cpp)
BENCH_BINS  := $(patsubst bench/%,$(BUILD)/bench/%,$(basename $(BENCH_SRCS)))
bench_module = $(firstword $(subst /, ,$(patsubst $(BUILD)/bench/%,%,$(1))))
bench_libs   = $(foreach m,$($(call bench_module,$(1))_TEST_LIBS),$(BUILD)/lib/libmv_$(m).a)
$(BUILD)/bench/%: $(BUILD)/obj/bench/%.c.o $$(call bench_libs,$$@)
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) -o $@ $< -Wl,--start-group $(call bench_libs,$@) -Wl,--end-group $(LDLIBS)
$(BUILD)/bench/%: $(BUILD)/obj/bench/%.cpp.o $$(call bench_libs,$$@)
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) -o $@ $< -Wl,--start-group $(call bench_libs,$@) -Wl,--end-group $(LDLIBS)

# ---- top-level targets -----------------------------------------------------
.PHONY: all deps run test tests asan bench clean check-includes soak
.DEFAULT_GOAL := all

all: $(BUILD)/mavric $(BUILD)/mavric_types.jar

deps:
	@tools/install-deps.sh

DEMO ?= reach --scenario scenarios/default.ini --goals 9
run: deps
	@$(MAKE) --no-print-directory all
	$(BUILD)/mavric $(DEMO)

tests: $(BUILD)/mavric $(BUILD)/mavric_types.jar $(TEST_BINS)

test: deps
	@$(MAKE) --no-print-directory tests
	@tools/check-includes.sh
	@tools/check-doc-links.sh
	@tools/run-tests.sh $(BUILD) $(TEST_BINS)

asan: deps
	@$(MAKE) --no-print-directory BUILD=build-asan OPT=-O1 \
	  SAN="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined" tests
	@ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/support/lsan.supp \
	  tools/run-tests.sh build-asan $(patsubst $(BUILD)/%,build-asan/%,$(TEST_BINS))

bench: deps
	@$(MAKE) --no-print-directory all $(BENCH_BINS)
	@tools/run-bench.sh $(BENCH_BINS)
	@tools/bench-rss.sh $(BUILD)/mavric

check-includes:
	@tools/check-includes.sh

# The long soak: the servo loop for SOAK_STEPS steps or an hour (make test runs 2000),
# printing resident memory, open fds and threads every 50 goals.
SOAK_STEPS ?= 100000
soak: deps
	@$(MAKE) --no-print-directory $(BUILD)/tests/control/test_soak
	MAVRIC_SOAK_STEPS=$(SOAK_STEPS) MAVRIC_SOAK_MAX_S=3600 $(BUILD)/tests/control/test_soak

clean:
	rm -rf build build-asan build-*

# The compiler writes the .d files; make must not try to remake them (with
# its built-in `%: %.o` rule and fuzz.mk's replay_%.o it would link
# build/obj/tests/fuzz/replay_log.d from a replay_log.d.o, and fail, after
# replay_main.c or the LCM types changed).
$(BUILD)/obj/%.d: ;
-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
