/* Fuzz target: the hardware INI readers, the arm's (src/drivers/dxl_config.c)
 * and the camera's (src/app/camera_config.c, which may sit in the same file).
 * Any bytes give either a checked description or one "FILE[:LINE]: why" line. */
#include <math.h>

#include "app/camera_config.h"
#include "drivers/dxl_config.h"
#include "fuzz_util.h"

static void check_camera(const char *path)
{
    mv_camera_file cf;
    char err[600];
    fuzz_msgs m;
    fuzz_msgs_begin(&m);
    mv_status s = camera_config_load(path, 1, &cf, err, sizeof err);
    fuzz_msgs_end(&m);
    fuzz_msgs_free(&m);
    if (s == MV_OK) {
        FUZZ_CHECK(cf.line >= 1, "no [camera] line");
        FUZZ_CHECK((cf.width == 0) == (cf.height == 0), "%dx%d", cf.width, cf.height);
        FUZZ_CHECK(isfinite(cf.fps) && isfinite(cf.exposure) && isfinite(cf.latency_ms) && isfinite(cf.timeout_s),
                   "a number that is not finite");
        return;
    }
    FUZZ_CHECK(s == MV_ERR_ARG, "camera status %d", (int)s);
    FUZZ_CHECK(!strncmp(err, path, strlen(path)) && err[strlen(path)] == ':', "message does not name the file: %s",
               err);
    FUZZ_CHECK(!strchr(err, '\n'), "message of more than one line: %s", err);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_write_file(data, size, ".ini");
    dxl_hw_config cfg;
    char err[600];
    fuzz_msgs m;
    fuzz_msgs_begin(&m);
    mv_status s = dxl_config_load(path, &cfg, err, sizeof err);
    fuzz_msgs_end(&m);
    fuzz_msgs_free(&m);
    if (s == MV_OK) {
        FUZZ_CHECK(cfg.n_joints >= 1 && cfg.n_joints <= DXL_MAX_JOINTS, "%d joints", cfg.n_joints);
        FUZZ_CHECK(cfg.protocol == 1 || cfg.protocol == 2, "protocol %d", cfg.protocol);
        for (int j = 0; j < cfg.n_joints; j++) {
            const dxl_joint_cfg *jc = &cfg.joints[j];
            FUZZ_CHECK(jc->model != NULL, "joint %d has no model", j);
            FUZZ_CHECK(jc->id >= 0 && jc->id <= 252, "joint %d id %d", j, jc->id);
            FUZZ_CHECK(isfinite(jc->min_deg) && isfinite(jc->max_deg) && jc->min_deg <= jc->max_deg,
                       "joint %d limits %g..%g", j, jc->min_deg, jc->max_deg);
            FUZZ_CHECK(isfinite(jc->max_speed_deg_s) && jc->max_speed_deg_s > 0, "joint %d speed %g", j,
                       jc->max_speed_deg_s);
            FUZZ_CHECK(isfinite(jc->zero_tick) && isfinite(jc->ticks_per_turn) && jc->ticks_per_turn > 0,
                       "joint %d ticks", j);
        }
    } else {
        FUZZ_CHECK(s == MV_ERR_ARG, "status %d", (int)s);
        FUZZ_CHECK(!strncmp(err, path, strlen(path)) && err[strlen(path)] == ':', "message does not name the file: %s",
                   err);
        FUZZ_CHECK(!strchr(err, '\n'), "message of more than one line: %s", err);
    }
    check_camera(path);
    return 0;
}
