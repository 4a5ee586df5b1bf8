/* The median of a few numbers, without qsort (which may allocate). */
#ifndef MV_MEDIAN_H
#define MV_MEDIAN_H

/* Sorts v[0..n) in place (insertion sort: meant for n of tens at most) and
 * returns its median, the mean of the middle two for even n; n >= 1. */
static inline double mv_median_sort(double *v, int n)
{
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && v[j - 1] > v[j]; j--) {
            double t = v[j];
            v[j] = v[j - 1];
            v[j - 1] = t;
        }
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

#endif
