#include "drivers/ini_file.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

/* inih's own reader (fgets) stops at a NUL byte without a word, so
 * "port = /dev/x", a NUL, then garbage reads as "port = /dev/x", and a binary
 * file as an empty, valid one. This one reads like fgets but ends the input
 * at the first NUL or control byte other than tab, CR and LF, and notes the
 * line, so that the file is refused naming it. It also counts lines and notes
 * section headers, which inih does not hand to handlers. */
static char *read_line(char *str, int num, void *stream)
{
    ini_file *ini = stream;
    int n = 0, c = 0;
    if (ini->binary_line || num < 2)
        return NULL;
    while (n < num - 1 && (c = getc(ini->f)) != EOF) {
        if (c < 0x20 && c != '\t' && c != '\r' && c != '\n') {
            ini->binary_line = ini->line + 1;
            return NULL;
        }
        str[n++] = (char)c;
        if (c == '\n')
            break;
    }
    if (c == EOF && ferror(ini->f))
        ini->read_errno = errno ? errno : EIO;
    if (n == 0)
        return NULL;
    str[n] = '\0';
    if (c == '\n' || c == EOF)
        ini->line++;
    /* A header, unless inih reads it as the next line of the last key's value
     * (an indented line after a key in the same section: INI_ALLOW_MULTILINE). */
    size_t indent = strspn(str, " \t");
    if (str[indent] == '[' && (indent == 0 || ini->keys == ini->keys_at_section)) {
        ini->section_line = ini->line;
        ini->keys_at_section = ini->keys;
    }
    return str;
}

static int on_key(void *user, const char *section, const char *name, const char *value)
{
    ini_file *ini = user;
    if (ini->error_line)
        return 0; /* inih goes on after an error: the first is the one said */
    ini->keys++;
    return ini->on_key(ini, ini->user, section, name, value);
}

int ini_file_fail(ini_file *ini, int line, const char *fmt, ...)
{
    if (!ini->error_line) {
        ini->error_line = line > 0 ? line : 1;
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(ini->why, sizeof ini->why, fmt, ap);
        va_end(ap);
    }
    return 0;
}

mv_status ini_file_error(char *err, size_t err_len, const char *path, int line, const char *fmt, ...)
{
    if (!err || !err_len)
        return MV_ERR_ARG;
    int n = line > 0 ? snprintf(err, err_len, "%s:%d: ", path, line) : snprintf(err, err_len, "%s: ", path);
    if (n >= 0 && (size_t)n < err_len) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err + n, err_len - (size_t)n, fmt, ap);
        va_end(ap);
    }
    return MV_ERR_ARG;
}

mv_status ini_file_read(const char *path, const char *what, ini_file_key_fn fn, void *user, ini_file *ini, char *err,
                      size_t err_len)
{
    char dummy[8];
    if (!err || !err_len) {
        err = dummy;
        err_len = sizeof dummy;
    }
    err[0] = '\0';
    memset(ini, 0, sizeof *ini);
    ini->on_key = fn;
    ini->user = user;
    ini->f = fopen(path, "r");
    if (!ini->f) {
        snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        return MV_ERR_IO;
    }
    int bad = ini_parse_stream(read_line, ini, on_key, ini);
    fclose(ini->f);
    ini->f = NULL;
    if (!ini->error_line && ini->binary_line)
        ini_file_fail(ini, ini->binary_line, "not a text file (a NUL or control byte): %s is an INI text", what);
    if (!ini->error_line && ini->read_errno) {
        snprintf(err, err_len, "%s: cannot read: %s", path, strerror(ini->read_errno));
        return MV_ERR_IO;
    }
    if (!ini->error_line && bad)
        ini_file_fail(ini, bad, "malformed line (expected [section] or key = value)");
    if (ini->error_line)
        return ini_file_error(err, err_len, path, ini->error_line, "%s", ini->why);
    return MV_OK;
}

int ini_file_long(const char *v, long *out)
{
    char *end;
    errno = 0;
    long x = strtol(v, &end, 10);
    if (end == v || *end || errno)
        return 0;
    *out = x;
    return 1;
}

int ini_file_double(const char *v, double *out)
{
    char *end;
    errno = 0;
    double x = strtod(v, &end);
    if (end == v || *end || errno || !isfinite(x))
        return 0;
    *out = x;
    return 1;
}

int ini_file_doubles(const char *v, double *out, int n, double lo, double hi, char *why, size_t wlen)
{
    const char *p = v;
    for (int i = 0; i < n; i++) {
        char *end;
        errno = 0;
        double x = strtod(p, &end);
        if (end == p || errno || !isfinite(x)) {
            if (n == 1)
                snprintf(why, wlen, "expected a number, got '%s'", v);
            else
                snprintf(why, wlen, "expected %d numbers separated by commas, got '%s'", n, v);
            return 0;
        }
        if (lo < hi && (x < lo || x > hi)) {
            snprintf(why, wlen, "%g is outside [%g, %g]", x, lo, hi);
            return 0;
        }
        out[i] = x;
        p = end + strspn(end, " \t");
        if (i + 1 < n) {
            if (*p != ',') {
                snprintf(why, wlen, "expected %d numbers separated by commas, got '%s'", n, v);
                return 0;
            }
            p++;
        }
    }
    if (*p) {
        if (n == 1)
            snprintf(why, wlen, "expected a number, got '%s'", v);
        else
            snprintf(why, wlen, "expected %d numbers, got more: '%s'", n, v);
        return 0;
    }
    return 1;
}
