/* Helpers the telemetry, replay and tools tests share: temp directories,
 * running the mavric binary and scripts, reading files. Header-only (each
 * test is one binary). */
#ifndef MV_TEST_TELEMETRY_UTIL_H
#define MV_TEST_TELEMETRY_UTIL_H

#include <arpa/inet.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "tmp_file.h"

/* The binary under test: $MAVRIC_BIN (tools/run-tests.sh sets it), else build/mavric. */
static inline const char *tu_bin(void)
{
    const char *b = getenv("MAVRIC_BIN");
    return b && *b ? b : "build/mavric";
}

/* The build directory the binary lives in (for the jar and Python classes). */
static inline const char *tu_build(void)
{
    static char dir[512];
    snprintf(dir, sizeof dir, "%s", tu_bin());
    char *slash = strrchr(dir, '/');
    if (slash)
        *slash = '\0';
    else
        snprintf(dir, sizeof dir, ".");
    return dir;
}

/* Runs a shell command line; returns its exit status (-1 if it died). */
static inline int tu_sh(const char *cmd)
{
    int rc = system(cmd);
    return rc != -1 && WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/* The whole file as a NUL-terminated string (caller frees), or NULL. */
static inline char *tu_slurp(const char *path, long *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    char *s = malloc((size_t)n + 1);
    if (s && fread(s, 1, (size_t)n, f) != (size_t)n) {
        free(s);
        s = NULL;
    }
    fclose(f);
    if (s)
        s[n] = '\0';
    if (size)
        *size = n;
    return s;
}

static inline int tu_write(const char *path, const void *data, long n)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return 0;
    int ok = fwrite(data, 1, (size_t)n, f) == (size_t)n;
    return fclose(f) == 0 && ok;
}

/* Does the file exist and contain `needle`? */
static inline int tu_file_has(const char *path, const char *needle)
{
    char *s = tu_slurp(path, NULL);
    int ok = s && strstr(s, needle) != NULL;
    free(s);
    return ok;
}

/* A loopback TCP port nobody listens on: bound, then closed. */
static inline int tu_closed_loopback_port(void)
{
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK)};
    socklen_t len = sizeof a;
    assert_int_equal(bind(fd, (struct sockaddr *)&a, sizeof a), 0);
    assert_int_equal(getsockname(fd, (struct sockaddr *)&a, &len), 0);
    close(fd);
    return ntohs(a.sin_port);
}

#endif
