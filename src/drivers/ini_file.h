/* Reading an INI file (libinih) the way all our readers want it: every problem
 * said once as "FILE:LINE: reason", a binary file refused rather than read as
 * an empty one, and the line of every section header known (inih reports keys
 * only). The scenario, the [camera] file and the [hardware] file each keep
 * their own key table and call ini_file_read with a handler; the framing and the
 * strict number parsing are here. */
#ifndef DRIVERS_INI_FILE_H
#define DRIVERS_INI_FILE_H

#include <stddef.h>
#include <stdio.h>

#include "common/mv_status.h"

typedef struct ini_file ini_file;

/* Called for every key = value; returns 1 to go on, 0 after ini_file_fail. */
typedef int (*ini_file_key_fn)(ini_file *ini, void *user, const char *section, const char *name, const char *value);

struct ini_file {
    FILE *f;
    int line;          /* physical lines read so far: the current key's line in a handler */
    int binary_line;   /* the first line with a byte no text has (a NUL or control byte), or 0 */
    int read_errno;    /* why reading failed (a directory, an I/O error), or 0 */
    int section_line;  /* the line of the latest [section] header, 0 before one */
    int keys;          /* key = value lines handed to the handler */
    int keys_at_section; /* keys when the latest [section] began (an indented line after a key continues it) */
    int error_line;    /* the first problem's line, or 0 */
    char why[300];     /* the first problem, without the file and line */
    ini_file_key_fn on_key;
    void *user;
};

/* Reads PATH, calling on_key(ini, user, ...) for every key. MV_OK when the
 * whole file was read and no handler refused a key; MV_ERR_IO when it cannot
 * be opened or read ("PATH: cannot open: ..." or "PATH: cannot read: ..." in
 * err); MV_ERR_ARG with "PATH:LINE: reason" in err for a binary file (`what`
 * names the kind of file: "a scenario" gives "a scenario is an INI text"), a
 * malformed line or a refused key. `ini` is the caller's, so that its lines
 * stay at hand for checks made after reading (ini_file_error). err may be NULL. */
mv_status ini_file_read(const char *path, const char *what, ini_file_key_fn on_key, void *user, ini_file *ini, char *err,
                      size_t err_len);

/* Records the first problem, at `line` (in a handler, the current key's:
 * ini->line), and returns 0, so that a handler can `return ini_file_fail(...)`. */
int ini_file_fail(ini_file *ini, int line, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/* err = "PATH:LINE: reason" ("PATH: reason" when line is 0), for a check made
 * after reading; returns MV_ERR_ARG. err may be NULL. */
mv_status ini_file_error(char *err, size_t err_len, const char *path, int line, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));

/* The whole of v as a number: no trailing text, no overflow, finite. */
int ini_file_long(const char *v, long *out);
int ini_file_double(const char *v, double *out);

/* n numbers separated by commas (spaces around them allowed), each in
 * [lo, hi] unless lo >= hi; on failure the reason is in why. */
int ini_file_doubles(const char *v, double *out, int n, double lo, double hi, char *why, size_t wlen);

#endif
