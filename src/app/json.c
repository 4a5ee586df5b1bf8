#include "app/json.h"

#include <math.h>

void json_string(FILE *out, const char *s)
{
    fputc('"', out);
    for (; s && *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(out, "\\%c", c);
        else if (c < 0x20)
            fprintf(out, "\\u%04x", c);
        else
            fputc(c, out);
    }
    fputc('"', out);
}

void json_number(FILE *out, double x)
{
    if (isfinite(x))
        fprintf(out, "%.10g", x);
    else
        fputs("null", out);
}

void json_numbers(FILE *out, const double *x, int n)
{
    fputc('[', out);
    for (int k = 0; k < n; k++) {
        if (k)
            fputc(',', out);
        json_number(out, x[k]);
    }
    fputc(']', out);
}
