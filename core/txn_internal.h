/* Internal to core/ (not a public header): what the commit protocol (txn.c) shares with the corpus leftover scan
 * (leftovers.c). Not installed, not for other modules. */
#ifndef EF_CORE_TXN_INTERNAL_H
#define EF_CORE_TXN_INTERNAL_H

#include <stddef.h>

#define TXN_PATH 4096

/* If leaf is ".X.new-T" or ".X.old-T" (a commit's staging or old folder), copies X into name
 * (size nsz) and returns 1; else 0. */
int ef_txn_leftover_name(const char *leaf, char *name, size_t nsz);

#endif
