/* The Jacobian estimate J (m x d: image features per control dimension) and
 * its batched Broyden update (paper, "Visual Servoing in MRCP Coordinates";
 * Jagersand et al. 1997, batched over the last T tuples as in Bonkovic et
 * al. 2008). All memory is inside the struct; nothing allocates. */
#ifndef MV_BROYDEN_H
#define MV_BROYDEN_H

#include "common/mv_limits.h"
#include "common/mv_status.h"

#define BROYDEN_MAX_M 6          /* (u, v, depth), or two such points stacked (a pose) */
#define BROYDEN_MAX_HISTORY 64   /* ceiling on T */

typedef struct {
    /* T: the update fits the last `history_len` tuples (A, dS). Paper: 10. */
    int history_len;
    /* mu / mean |A|^2 over the window: how strongly each update is pulled
     * toward the previous J (see broyden.c). Must be > 0. Default 0.1. */
    double reg_rel;
    /* Tuples with |A| below this (action units) carry no information about
     * J and are ignored. Default 1e-9. */
    double min_action_norm;
} broyden_params;

typedef struct {
    broyden_params p;
    int m, d;
    double J[BROYDEN_MAX_M * MV_MAX_DOF]; /* row-major m x d, dS per unit action */
    /* Ring of the last tuples: a[k] (d), ds[k] (m); `count` valid, newest at
     * (head - 1) mod history_len. */
    double a[BROYDEN_MAX_HISTORY][MV_MAX_DOF];
    double ds[BROYDEN_MAX_HISTORY][BROYDEN_MAX_M];
    int head, count;
} broyden;

broyden_params broyden_params_default(void);

/* J = 0, empty history. 1 <= m <= BROYDEN_MAX_M, 1 <= d <= MV_MAX_DOF. */
mv_status broyden_init(broyden *b, const broyden_params *p, int m, int d);

/* Forget the tuples (J is kept). */
void broyden_clear_history(broyden *b);

/* Overwrite J (row-major m x d). */
mv_status broyden_set_jacobian(broyden *b, const double *J);

/* Set column i of J to ds / eps (the probe initialisation J0). */
mv_status broyden_set_column(broyden *b, int i, const double *ds, double eps);

/* Append the tuple (a, ds) to the window without touching J. */
mv_status broyden_push(broyden *b, const double *a, const double *ds);

/* Append (a, ds) and refit J over the window (the batched Broyden update).
 * A tuple with |a| < min_action_norm is dropped and J is left as it was.
 * MV_ERR_ARG on NULL or non-finite input; MV_ERR_NUMERIC if the solve fails
 * (J is then unchanged). Never allocates. */
mv_status broyden_update(broyden *b, const double *a, const double *ds);

#endif
