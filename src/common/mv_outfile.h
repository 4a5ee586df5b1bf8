/* Output files that are whole or absent: a result file (CSV, TSV, JSON) is
 * written to a temporary file beside it and renamed over the final name only
 * when every byte reached the file system (every fprintf, the flush and the
 * close checked). A full disk, a quota or a file-size limit therefore leaves
 * the previous file (or none), never a half-written one, and the caller gets
 * one line saying which file and why. */
#ifndef MV_OUTFILE_H
#define MV_OUTFILE_H

#include <stdio.h>

#include "common/mv_status.h"

typedef struct {
    FILE *f;          /* write here (fprintf, fwrite); NULL when not open */
    char path[512];   /* the final name */
    char tmp[540];    /* the temporary one: "<dir>/.<name>.tmp-XXXXXX" */
} mv_outfile;

/* Creates the temporary file. MV_ERR_IO with "PATH: cannot write: why" in
 * err (if not NULL) when it cannot be created; o->f is NULL then. */
mv_status mv_outfile_open(mv_outfile *o, const char *path, char *err, int err_len);
/* Flushes, closes and renames onto the final name. MV_ERR_IO with one line in
 * err when any write, the close or the rename failed: the temporary file is
 * removed and the final name left as it was. Accepts a file that failed to
 * open (returns MV_ERR_IO). */
mv_status mv_outfile_commit(mv_outfile *o, char *err, int err_len);
/* Closes and removes the temporary file (a run that failed elsewhere). */
void mv_outfile_abort(mv_outfile *o);
/* Removes every temporary file still open (not committed nor aborted):
 * async-signal-safe, for a signal handler about to _exit (a second Ctrl-C,
 * common/mv_stop.c), so that no temporary is left behind. */
void mv_outfile_unlink_open_now(void);

#endif
