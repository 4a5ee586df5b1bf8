#include "common/mv_textline.h"

#include <errno.h>

char *mv_textline_read(char *str, int num, mv_textline *r)
{
    int n = 0, c = 0;
    if (r->binary_line || num < 2)
        return NULL;
    while (n < num - 1 && (c = getc(r->f)) != EOF) {
        if (c < 0x20 && c != '\t' && c != '\r' && c != '\n') {
            r->binary_line = r->line + 1;
            return NULL;
        }
        str[n++] = (char)c;
        if (c == '\n')
            break;
    }
    if (c == EOF && ferror(r->f))
        r->read_errno = errno ? errno : EIO;
    if (n == 0)
        return NULL;
    str[n] = '\0';
    if (c == '\n' || c == EOF)
        r->line++;
    return str;
}
