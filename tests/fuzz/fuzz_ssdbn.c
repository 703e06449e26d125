/* libFuzzer target for the SS_DBN model-file parser (trainer/ssdbn.h). A parsed model is
 * written back to text, parsed again, and must give the same text (exact round trip). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "trainer/ssdbn.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    EfSsdbn *m = NULL;
    if (ef_ssdbn_parse((const char *)data, size, "fuzz.ssdbn", &m) != 0) return 0;
    char *t1 = NULL, *t2 = NULL;
    size_t n1 = 0, n2 = 0;
    EfSsdbn *r = NULL;
    if (ef_ssdbn_to_text(m, &t1, &n1) == 0 && ef_ssdbn_parse(t1, n1, "fuzz2.ssdbn", &r) == 0 &&
        ef_ssdbn_to_text(r, &t2, &n2) == 0) {
        if (n1 != n2 || memcmp(t1, t2, n1) != 0) abort();
    }
    free(t1);
    free(t2);
    ef_ssdbn_free(r);
    ef_ssdbn_free(m);
    return 0;
}
