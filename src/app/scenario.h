/* Scenario files: INI, read with libinih, mapped one to one onto the
 * simulator's parameters and the exploration plan. scenarios/README.md
 * documents every key. A missing key keeps its default; an unknown section or
 * key, or a malformed or out-of-range value, is an error naming file:line. */
#ifndef MV_APP_SCENARIO_H
#define MV_APP_SCENARIO_H

#include "recog/explore.h"
#include "sim_ode/sim.h"

typedef struct {
    char path[512];
    char name[128];          /* file name without directory and .ini */
    sim_params sim;
    explore_params explore;  /* its seed follows [scene] seed unless [explore] seed is given */
    /* [robot] tool_change_at_step, tool_after: the simulated arm's tool is
     * swapped before that robot action (counted from 1 since the world was
     * made; 0: never), as a person would (drivers/robot.h). */
    int tool_change_at_step;
    sim_tool tool_after;
} mv_scenario;

void scenario_default(mv_scenario *sc);
/* Sets the scene seed and the seeds derived from it (exploration). */
void scenario_set_seed(mv_scenario *sc, uint64_t seed);
/* Reads `path` over the defaults. On error, `err` (if not NULL) holds one
 * line "FILE:LINE: [section] key: why" and the return is MV_ERR_ARG (bad
 * content) or MV_ERR_IO (cannot read the file). */
mv_status scenario_load(const char *path, mv_scenario *sc, char *err, int err_len);

#endif
