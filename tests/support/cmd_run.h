/* Running the mavric binary from a test: its exit status and what it printed. */
#ifndef MV_TEST_CMD_RUN_H
#define MV_TEST_CMD_RUN_H

typedef struct {
    int status;       /* exit status, or -1 if it did not exit normally */
    char out[16384];  /* stdout, truncated */
    char err[16384];  /* stderr, truncated */
} cmd_result;

/* Runs "$MAVRIC_BIN <args>" (MAVRIC_BIN defaults to build/mavric) through
 * the shell; args must be shell-safe. */
void cmd_run(cmd_result *r, const char *args);
/* cmd_run of a printf-formatted argument line. */
void cmd_runf(cmd_result *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* The number after "key": in a one-line JSON object (the first, if it is a
 * list); fails the test when absent or not a number. */
double json_field(const char *json, const char *key);
/* The binary's path. */
const char *cmd_bin(void);

#endif
