#include "cmd_run.h"

#include "mv_test.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

const char *cmd_bin(void)
{
    const char *b = getenv("MAVRIC_BIN");
    return b && *b ? b : "build/mavric";
}

static void slurp(const char *path, char *buf, size_t len)
{
    FILE *f = fopen(path, "r");
    size_t n = f ? fread(buf, 1, len - 1, f) : 0;
    buf[n] = '\0';
    if (f)
        fclose(f);
    unlink(path);
}

void cmd_run(cmd_result *r, const char *args)
{
    char out_path[] = "/tmp/mavric-out-XXXXXX", err_path[] = "/tmp/mavric-err-XXXXXX";
    close(mkstemp(out_path));
    close(mkstemp(err_path));
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "%s %s >%s 2>%s </dev/null", cmd_bin(), args, out_path, err_path);
    int s = system(cmd);
    r->status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
    slurp(out_path, r->out, sizeof r->out);
    slurp(err_path, r->err, sizeof r->err);
}

void cmd_runf(cmd_result *r, const char *fmt, ...)
{
    char args[3072];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(args, sizeof args, fmt, ap);
    va_end(ap);
    if (n < 0 || (size_t)n >= sizeof args)
        fail_msg("command line too long: %s", fmt);
    cmd_run(r, args);
}

double json_field(const char *json, const char *key)
{
    char pat[96];
    snprintf(pat, sizeof pat, "\"%s\":", key);
    const char *p = strstr(json, pat);
    if (!p)
        fail_msg("no \"%s\" in %.300s", key, json);
    p += strlen(pat);
    if (*p == '[') /* the first of a list */
        p++;
    char *end;
    double x = strtod(p, &end);
    if (end == p)
        fail_msg("\"%s\" is not a number in %.300s", key, json);
    return x;
}
