#include "common/mv_stop.h"

#include <signal.h>
#include <string.h>
#include <unistd.h>

#include "common/mv_outfile.h"

static volatile sig_atomic_t stop_signo;

static void on_stop_signal(int signo)
{
    /* A process-directed signal may land on any thread (the renderer's and
     * LCM's too), so two can be handled at once: an atomic exchange makes
     * exactly one of them the first. */
    int first = __atomic_exchange_n(&stop_signo, signo, __ATOMIC_SEQ_CST);
    if (first) {
        stop_signo = first;
        /* Only async-signal-safe calls here: unlink, write and _exit. A
         * result file being written is left absent, never half-written: its
         * temporary goes (stdout's buffer is not flushed either). */
        mv_outfile_unlink_open_now();
        static const char msg[] = "\nmavric: second signal: exiting at once\n";
        ssize_t w = write(STDERR_FILENO, msg, sizeof msg - 1);
        (void)w;
        _exit(128 + signo);
    }
}

void mv_stop_install(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART; /* reads and writes in progress carry on */
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

int mv_stop_signal(void) { return stop_signo; }

const char *mv_stop_name(int signo)
{
    return signo == SIGINT ? "SIGINT" : signo == SIGTERM ? "SIGTERM" : "a signal";
}
