#include "core/alloc.h"

#include <limits.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"

void *ef_malloc(size_t size)
{
    void *p = malloc(size ? size : 1);
    if (!p) ef_error_set(EF_ERR_NOMEM, "out of memory allocating %zu bytes", size);
    return p;
}

void *ef_calloc(size_t n, size_t size)
{
    if (size && n > SIZE_MAX / size) {
        ef_error_set(EF_ERR_NOMEM, "allocation of %zu x %zu bytes overflows", n, size);
        return NULL;
    }
    void *p = calloc(n ? n : 1, size ? size : 1);
    if (!p) ef_error_set(EF_ERR_NOMEM, "out of memory allocating %zu x %zu bytes", n, size);
    return p;
}

void *ef_malloc_array(size_t n, size_t size)
{
    if (size && n > SIZE_MAX / size) {
        ef_error_set(EF_ERR_NOMEM, "allocation of %zu x %zu bytes overflows", n, size);
        return NULL;
    }
    return ef_malloc(n * size);
}

void *ef_realloc_array(void *p, size_t n, size_t size)
{
    if (size && n > SIZE_MAX / size) {
        ef_error_set(EF_ERR_NOMEM, "allocation of %zu x %zu bytes overflows", n, size);
        return NULL;
    }
    size_t bytes = n * size;
    void *q = realloc(p, bytes ? bytes : 1);
    if (!q) ef_error_set(EF_ERR_NOMEM, "out of memory allocating %zu x %zu bytes", n, size);
    return q;
}

char *ef_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = ef_malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

int ef_grow_capacity(int cap, int need, int first)
{
    if (need <= cap) return cap;
    long long nc = cap > 0 ? 2LL * cap : (first > 0 ? first : 1); /* no int overflow on the way */
    while (nc < need) nc *= 2;
    return nc > INT_MAX ? INT_MAX : (int)nc;
}

void *ef_grow_array(void *p, int *cap, int need, size_t size, int first)
{
    if (need <= *cap) return p;
    int nc = ef_grow_capacity(*cap, need, first);
    void *q = ef_realloc_array(p, (size_t)nc, size);
    if (q) *cap = nc;
    return q;
}
