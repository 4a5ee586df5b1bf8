#include "tmp_file.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "mv_test.h"

static char path[64];

static void remove_last(void)
{
    if (path[0])
        unlink(path);
}

const char *tu_tmp_file(const void *data, size_t len)
{
    static int registered;
    if (!registered)
        registered = !atexit(remove_last);
    remove_last();
    snprintf(path, sizeof path, "/tmp/mavric-test-XXXXXX");
    int fd = mkstemp(path);
    if (fd < 0)
        fail_msg("cannot make a file under /tmp");
    FILE *f = fdopen(fd, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, len, f), len);
    assert_int_equal(fclose(f), 0);
    return path;
}

const char *tu_tmp_text(const char *text) { return tu_tmp_file(text, strlen(text)); }

void tu_tmpdir(char *dir, size_t n, const char *tag)
{
    snprintf(dir, n, "/tmp/mavric-%s-XXXXXX", tag);
    if (!mkdtemp(dir))
        dir[0] = '\0';
}

void tu_rmdir(const char *dir)
{
    char cmd[600];
    if (dir[0] && strncmp(dir, "/tmp/mavric-", 12) == 0 && !strchr(dir, '\'')) {
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
        if (system(cmd) != 0)
            fprintf(stderr, "could not remove %s\n", dir);
    }
}

const char *tu_path(const char *dir, const char *name)
{
    static char ring[8][160];
    static int next;
    char *p = ring[next++ % 8];
    if (snprintf(p, sizeof ring[0], "%s/%s", dir, name) >= (int)sizeof ring[0])
        fail_msg("path too long: %s/%s", dir, name);
    return p;
}
