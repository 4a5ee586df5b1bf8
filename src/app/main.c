/* mavric: finds a subcommand among those registered with MV_COMMAND and runs it. */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "app/commands.h"
#include "app/telemetry.h"
#include "common/mv_stop.h"

static void usage(FILE *out)
{
    fprintf(out, "usage: mavric COMMAND [OPTIONS]   (mavric COMMAND --help for its options)\n\n"
                 "Morphology-agnostic visual robotic control: the arm finds its own end-effector\n"
                 "from a camera alone, then servoes it.\n\ncommands:\n");
    for (const mv_command *c = __start_mv_commands; c < __stop_mv_commands; c++)
        fprintf(out, "  %-13s %s\n", c->name, c->summary);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return 0;
    }
    for (const mv_command *c = __start_mv_commands; c < __stop_mv_commands; c++)
        if (strcmp(c->name, argv[1]) == 0) {
            mv_stop_install();
            int status = c->run(argc - 1, argv + 1);
            int sig = mv_stop_signal();
            if (sig) {
                fprintf(stderr, "mavric: %s: stopped by %s: robot stopped, log closed\n", c->name, mv_stop_name(sig));
                fflush(stdout);
                return 128 + sig;
            }
            /* The results (--json, tables) go to stdout: a write that failed
             * there (a full disk, a closed pipe) is a failed run, said once. */
            errno = 0;
            if (fflush(stdout) != 0 || ferror(stdout)) {
                fprintf(stderr, "mavric: %s: cannot write the output to stdout: %s\n", c->name,
                        strerror(errno ? errno : EIO));
                return status ? status : 1;
            }
            /* Telemetry that lost messages said so at close: not a success. */
            return status == 0 && telemetry_lost_any() ? 1 : status;
        }
    fprintf(stderr, "mavric: unknown command '%s' (mavric --help lists them)\n", argv[1]);
    return 2;
}
