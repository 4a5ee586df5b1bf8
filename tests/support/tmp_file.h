/* Files a test writes for the code under test to read: each under /tmp with a
 * name of its own (mkstemp), so that tests run side by side do not collide. */
#ifndef TU_TMP_FILE_H
#define TU_TMP_FILE_H

#include <stddef.h>

/* Writes len bytes to a new file and returns its path, valid until the next
 * call (which removes the file first; the last one goes at exit). Fails the
 * test if it cannot. */
const char *tu_tmp_file(const void *data, size_t len);

/* tu_tmp_file of a NUL-terminated text. */
const char *tu_tmp_text(const char *text);

#endif
