/* libFuzzer target for the FAP -> landmark map file parser (fapgen/fapmap.h). A map that
 * parses is also applied to a fixed face (exercises the coefficients it read). */
#include <stdint.h>
#include <stdlib.h>

#include "fapgen/fapmap.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    EfFapMap *m = NULL;
    if (ef_fapmap_parse((const char *)data, size, "fuzz.fapmap", &m) == 0) {
        EfShape face, out;
        for (int i = 0; i < EF_SHAPE_N; i++) {
            face.x[i] = 100 + 3 * (i % 17) + (i >= 36 && i < 48 ? (i < 42 ? -20 : 20) : 0);
            face.y[i] = 100 + 2 * i;
        }
        double fap[EF_FAPMAP_NFAP] = {100, 50, 50, 80, 80, 80, 20, 40, 40, 120, 150, 30};
        (void)ef_fapmap_apply(m, &face, fap, &out);
        ef_fapmap_free(m);
    }
    return 0;
}
