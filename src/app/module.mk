app_TEST_LIBS := app eval control drivers recog servo mi track sim_ode lcmtypes common

# The hardware-in-the-loop test links the app's objects (for its commands),
# the dynamixel backend instead of the sim one, and the emulated servo bus.
test_hil_dynamixel_OBJS = $(filter-out %/main.c.o,$(app_OBJS)) \
    $(BUILD)/obj/src/drivers/robot_dynamixel.c.o $(BUILD)/obj/tests/drivers/emu_bus.c.o \
    $(BUILD)/obj/tests/app/hil_servos.c.o
test_hil_dynamixel_LDFLAGS = $(DXL_SP_WRAP)

# The real cell in the loop: the dynamixel and openni2 backends (whatever
# DRIVER and CAMERA are) on the emulated bus and the emulated RGB-D device,
# both fed by a simulated cell the test owns.
test_hil_openni2_OBJS = $(filter-out %/main.c.o,$(app_OBJS)) \
    $(BUILD)/obj/src/drivers/robot_dynamixel.c.o $(BUILD)/obj/src/drivers/camera_openni2.c.o \
    $(BUILD)/obj/tests/drivers/emu_bus.c.o $(BUILD)/obj/tests/drivers/emu_oni.c.o \
    $(BUILD)/obj/tests/app/hil_servos.c.o
test_hil_openni2_LDFLAGS = $(DXL_SP_WRAP) $(EMU_ONI_WRAP)
