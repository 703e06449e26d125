/* libFuzzer target for the SS_DBN accumulator-file parser (trainer/ssdbn.h). A parsed
 * accumulator must survive the M-step (no crash, no NaN model is accepted silently). */
#include <stdint.h>
#include <stdlib.h>

#include "trainer/ssdbn.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    EfSsdbnAcc *a = NULL;
    if (ef_ssdbn_acc_parse((const char *)data, size, "fuzz.acc", &a) != 0) return 0;
    EfSsdbn *m = ef_ssdbn_acc_mstep(a);
    ef_ssdbn_free(m);
    ef_ssdbn_acc_free(a);
    return 0;
}
