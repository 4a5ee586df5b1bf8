/* Files and directories a test writes for the code under test: each under
 * /tmp with a name of its own (mkstemp, mkdtemp), so that tests run side by
 * side do not collide. */
#ifndef TU_TMP_FILE_H
#define TU_TMP_FILE_H

#include <stddef.h>

/* Writes len bytes to a new file and returns its path, valid until the next
 * call (which removes the file first; the last one goes at exit). Fails the
 * test if it cannot. */
const char *tu_tmp_file(const void *data, size_t len);

/* tu_tmp_file of a NUL-terminated text. */
const char *tu_tmp_text(const char *text);

/* A fresh directory /tmp/mavric-TAG-XXXXXX (mkdtemp) for one test, in dir
 * (n bytes); dir is "" if it cannot be made. */
void tu_tmpdir(char *dir, size_t n, const char *tag);
/* Removes a directory tu_tmpdir made, and all in it; anything not under
 * /tmp/mavric- is left alone. */
void tu_rmdir(const char *dir);
/* "dir/name", in one of 8 buffers used in turn (valid for the next 7 calls). */
const char *tu_path(const char *dir, const char *name);

#endif
