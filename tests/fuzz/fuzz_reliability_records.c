/* libFuzzer target: issue 26's two record parsers, read from files as the commands read them:
 * the ownership manifest `.emofap-written` (core/owned.h; first byte even) and the .fap's pair
 * record `# emofap-pair ...` (core/fapobs.h; first byte odd). */
#define _GNU_SOURCE
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/error.h"
#include "core/fapobs.h"
#include "core/owned.h"

static char g_dir[64];

static void cleanup(void)
{
    const char *names[] = {"a.png", "obs.csv", "obs.fusion", "f.fap", ".emofap-written"};
    char p[128];
    for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
        snprintf(p, sizeof p, "%s/%s", g_dir, names[i]);
        unlink(p);
    }
    rmdir(g_dir);
}

static void put(const char *name, const uint8_t *data, size_t size)
{
    char p[128];
    snprintf(p, sizeof p, "%s/%s", g_dir, name);
    FILE *fp = fopen(p, "wb");
    if (!fp) __builtin_trap();
    if (size && fwrite(data, 1, size, fp) != size) __builtin_trap();
    fclose(fp);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!g_dir[0]) {
        snprintf(g_dir, sizeof g_dir, "/tmp/fuzz-reliability-XXXXXX");
        if (!mkdtemp(g_dir)) __builtin_trap();
        atexit(cleanup);
        put("a.png", (const uint8_t *)"png", 3);
        put("obs.csv", (const uint8_t *)"frame,evaluation,activation\n", 28);
        put("obs.fusion", (const uint8_t *)"fuse=ewe\n", 9);
    }
    if (size == 0) return 0;
    char p[128];
    if (data[0] % 2 == 0) {
        put(EF_OWNED_MANIFEST, data + 1, size - 1);
        EfOwned *o = ef_owned_load(g_dir);
        if (!o) __builtin_trap(); /* NULL only out of memory */
        snprintf(p, sizeof p, "%s/a.png", g_dir);
        const int h = ef_owned_has(o, "a.png", p);
        if (h != 0 && h != 1) __builtin_trap();
        ef_owned_free(o);
    } else {
        put("f.fap", data + 1, size - 1);
        char f[128];
        snprintf(f, sizeof f, "%s/f.fap", g_dir);
        snprintf(p, sizeof p, "%s/obs.csv", g_dir);
        const int rc = ef_fapobs_check(f, p);
        if (rc != 0 && rc != EF_ERR_FORMAT && rc != EF_ERR_IO && rc != EF_ERR_NOTFOUND && rc != EF_ERR_RANGE) __builtin_trap();
    }
    ef_error_clear();
    return 0;
}
