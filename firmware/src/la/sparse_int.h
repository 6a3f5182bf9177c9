/* sparse_int.h -- internal interface between the sparse la files (not installed). */
#ifndef RTHS_LA_SPARSE_INT_H
#define RTHS_LA_SPARSE_INT_H

#include "rths/sparse.h"

/* Orderings of the symmetric pattern of A (full storage): perm[new] = old.
 * Configuration time, static scratch (sparse_order.c).  n_super (may be NULL) receives
 * the number of vertices of the compressed graph. */
rths_status rths_la_sp_order(const rths_la_csr *A, uint32_t order, uint32_t *perm,
                             uint32_t *n_super);

#endif
