#include "core/alloc.h"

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
