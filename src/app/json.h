/* Writing the one-line JSON results commands print with --json. */
#ifndef MV_APP_JSON_H
#define MV_APP_JSON_H

#include <stdio.h>

/* Writes s as a JSON string literal, quotes included. */
void json_string(FILE *out, const char *s);
/* Writes a number, or null when it is not finite (JSON has no NaN). */
void json_number(FILE *out, double x);
/* Writes x[0..n) as a JSON array of numbers (json_number each). */
void json_numbers(FILE *out, const double *x, int n);

#endif
