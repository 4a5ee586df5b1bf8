/* A line reader for libinih (ini_parse_stream) that refuses binary input:
 * inih's own (fgets) stops at a NUL byte without a word, so "port = /dev/x",
 * a NUL, then garbage reads as "port = /dev/x" and a binary file as an empty,
 * valid one. This one reads like fgets but ends the input at the first NUL or
 * control byte (other than tab, CR and LF) and says on which line, so that the
 * caller refuses the file naming file:line. */
#ifndef MV_TEXTLINE_H
#define MV_TEXTLINE_H

#include <stdio.h>

typedef struct {
    FILE *f;
    int line;        /* physical lines read so far */
    int binary_line; /* the first line with a byte no text has, or 0 */
    int read_errno;  /* why reading failed (a directory, an I/O error), or 0 */
} mv_textline;

/* fgets(str, num, r->f), ending the input (NULL) at a binary byte. */
char *mv_textline_read(char *str, int num, mv_textline *r);

#endif
