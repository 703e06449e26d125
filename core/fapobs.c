/* A .fap and its observation CSV as one result (core/fapobs.h). */
#define _GNU_SOURCE
#include "core/fapobs.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/error.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "core/owned.h"
#include "core/tmpname.h"

#define RECORD "emofap-pair"

static uint64_t fnv1a64(const char *p, size_t n)
{
    uint64_t h = 1469598103934665603ULL;
    for (size_t i = 0; i < n; i++) {
        h ^= (unsigned char)p[i];
        h *= 1099511628211ULL;
    }
    return h;
}

/* The hash of the file at path into hex (17 bytes); 0 or the read error. */
static int file_hash(const char *path, char hex[17])
{
    size_t len = 0;
    char *t = ef_read_file(path, (size_t)1 << 30, &len);
    if (!t) return ef_error_code();
    snprintf(hex, 17, "%016" PRIx64, fnv1a64(t, len));
    free(t);
    return 0;
}

static const char *leaf_of(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

/* The pair record of the .fap at path (one line, the file's last):
 *     # emofap-pair LEAF HEX [RLEAF RHEX]
 * *found 0 when absent (no file, no record); leaf and hex ("none" or 16 hex digits)
 * otherwise; rleaf/rhex the optional companion record's (rleaf "" when the line has none).
 * Reads the last 1 KiB only. */
typedef struct {
    int found;
    char leaf[NAME_MAX + 1], hex[32], rleaf[NAME_MAX + 1], rhex[32];
} PairRecord;

static void read_record(const char *path, PairRecord *r)
{
    memset(r, 0, sizeof *r);
    const int fd = open(path, O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) return;
    char buf[1025];
    const off_t end = lseek(fd, 0, SEEK_END);
    const off_t from = end > 1024 ? end - 1024 : 0;
    ssize_t n = end > 0 ? pread(fd, buf, (size_t)(end - from), from) : 0;
    close(fd);
    if (n <= 0) return;
    buf[n] = '\0';
    while (n > 0 && (buf[n - 1] == '\n' || buf[n - 1] == '\r')) buf[--n] = '\0';
    char *line = strrchr(buf, '\n');
    line = line ? line + 1 : buf;
    char fmt[96];
    snprintf(fmt, sizeof fmt, "# " RECORD " %%%zus %%%zus %%%zus %%%zus", sizeof r->leaf - 1, sizeof r->hex - 1,
             sizeof r->rleaf - 1, sizeof r->rhex - 1);
    const int got = sscanf(line, fmt, r->leaf, r->hex, r->rleaf, r->rhex);
    if (got == 2 || got == 4) r->found = 1;
    /* the companion is a file beside the .fap: a name with a slash is not ours */
    if (got != 4 || strchr(r->rleaf, '/') || !strcmp(r->rleaf, "..")) r->rleaf[0] = r->rhex[0] = '\0';
    if (!r->found) r->leaf[0] = r->hex[0] = '\0';
}

/* 0 if the file at path has the bytes hex names; EF_ERR_FORMAT naming both files if not (or if
 * it is absent). */
static int check_partner(const char *fap_path, const char *path, const char *hex)
{
    char now[17];
    if (!strcmp(hex, "none"))
        return ef_error_set(EF_ERR_FORMAT, "%s: %s was written without observations, so %s is stale (a run was "
                            "interrupted, or the file was put there by hand): run emofap fapgen (or synth) again, "
                            "or remove %s", path, fap_path, path, path);
    if (ef_path_kind(path) != 'f')
        return ef_error_set(EF_ERR_FORMAT, "%s: missing, but %s was written with it (a run was interrupted, or the "
                            "file was removed by hand): run emofap fapgen (or synth) again", path, fap_path);
    int rc = file_hash(path, now);
    if (rc) return rc;
    if (strcmp(now, hex) != 0)
        return ef_error_set(EF_ERR_FORMAT, "%s: not the observations written with %s (they are from different runs: "
                            "a run was interrupted between the two files, or one was replaced): run emofap fapgen "
                            "(or synth) again", path, fap_path);
    return 0;
}

/* The path of leaf beside the file at path. */
static int sibling(char *out, size_t sz, const char *path, const char *leaf)
{
    const char *s = strrchr(path, '/');
    const int dn = s ? (int)(s - path + 1) : 0;
    if ((size_t)snprintf(out, sz, "%.*s%s", dn, path, leaf) >= sz) return ef_error_set(EF_ERR_RANGE, "%s: path too long", path);
    return 0;
}

int ef_fapobs_check(const char *fap_path, const char *obs_path)
{
    PairRecord r;
    read_record(fap_path, &r);
    if (!r.found || strcmp(r.leaf, leaf_of(obs_path)) != 0) return 0;
    if (!strcmp(r.hex, "none") && ef_path_kind(obs_path) == 'f') return check_partner(fap_path, obs_path, r.hex);
    if (!strcmp(r.hex, "none")) return 0;
    int rc = check_partner(fap_path, obs_path, r.hex);
    if (rc == 0 && r.rleaf[0]) {
        char rp[PATH_MAX];
        if ((rc = sibling(rp, sizeof rp, fap_path, r.rleaf)) == 0) rc = check_partner(fap_path, rp, r.rhex);
    }
    return rc;
}

int ef_corpus_obs_check(const EfCorpus *c, const char *id)
{
    char f[4096], o[4096];
    int rc;
    if ((rc = ef_corpus_seq_path(c, id, "faps.fap", f, sizeof f)) != 0 ||
        (rc = ef_corpus_seq_path(c, id, "obs.csv", o, sizeof o)) != 0)
        return rc;
    return ef_fapobs_check(f, o);
}

/* An earlier file at path that the new .fap does not pair with: removed when the old .fap's
 * record proves it wrote it (hex, the hash it recorded for that leaf; NULL: no proof), else
 * moved to a dated backup beside it (the warning says where). */
static int retire(const char *path, const char *hex, int *stale)
{
    char now[17];
    if (file_hash(path, now) != 0) return ef_error_code();
    if (hex && !strcmp(hex, now)) {
        if (unlink(path) != 0) return ef_error_set(EF_ERR_IO, "%s: cannot remove the stale file: %s", path, strerror(errno));
    } else {
        char base[PATH_MAX], bak[PATH_MAX];
        snprintf(base, sizeof base, "%s.backup", path);
        int rc = ef_backup_name(bak, sizeof bak, base);
        if (rc) return rc;
        if (rename(path, bak) != 0) return ef_error_set(EF_ERR_IO, "%s: cannot move to %s: %s", path, bak, strerror(errno));
        ef_log_warn("%s: not written with the previous %s, and the new one has no observations: moved to %s", path,
                    leaf_of(path), bak);
    }
    if (stale) *stale = 1;
    return 0;
}

static void fsync_dir_of(const char *path)
{
    char d[PATH_MAX];
    snprintf(d, sizeof d, "%s", path);
    char *s = strrchr(d, '/');
    if (s == d) s[1] = '\0';
    else if (s) *s = '\0';
    else snprintf(d, sizeof d, ".");
    const int fd = open(d, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd >= 0) {
        fsync(fd);
        close(fd);
    }
}

/* One file of the result staged under a temporary beside its target (*tmp), the old one kept
 * under a hidden link (*keep) until the .fap is in. */
typedef struct {
    const char *path;
    char tmp[PATH_MAX], keep[PATH_MAX];
    int in; /* renamed in */
} Part;

static int part_stage_keep(Part *p)
{
    if (ef_path_kind(p->path) != 'f') return 0;
    int rc = ef_temp_name(p->keep, sizeof p->keep, p->path, "tmp", "-old");
    if (rc) return rc;
    if (link(p->path, p->keep) != 0) {
        p->keep[0] = '\0';
        return ef_error_set(EF_ERR_IO, "%s: cannot keep the old file while committing: %s", p->path, strerror(errno));
    }
    return 0;
}

static int part_rename_in(Part *p)
{
    if (rename(p->tmp, p->path) != 0) return ef_error_set(EF_ERR_IO, "%s: cannot rename the new file in: %s", p->path, strerror(errno));
    p->tmp[0] = '\0';
    p->in = 1;
    return 0;
}

/* After a failed .fap rename: the old file back (or the new one out when there was none). */
static void part_undo(Part *p)
{
    if (!p->in) return;
    if (p->keep[0] && rename(p->keep, p->path) == 0) p->keep[0] = '\0';
    else if (!p->keep[0]) unlink(p->path);
}

static void part_clean(Part *p)
{
    if (p->tmp[0]) unlink(p->tmp);
    if (p->keep[0]) unlink(p->keep);
}

int ef_fapobs_write(const char *fap_path, const EfFapSeq *fs, const char *obs_path, const EfObs *ob, int *stale)
{
    return ef_fapobs_write_rec(fap_path, fs, obs_path, ob, NULL, NULL, 0, stale);
}

int ef_fapobs_write_rec(const char *fap_path, const EfFapSeq *fs, const char *obs_path, const EfObs *ob,
                        const char *rec_path, const char *rec, size_t rec_len, int *stale)
{
    char tf[PATH_MAX] = "", hex[17] = "none", rhex[17] = "", note[2 * NAME_MAX + 96];
    Part po = {.path = obs_path}, pr = {.path = rec_path};
    PairRecord old;
    int rc;
    const int with_rec = ob && rec_path && rec;
    if (stale) *stale = 0;
    if ((rc = ef_check_writable_file(fap_path)) != 0 || (rc = ef_check_writable_file(obs_path)) != 0) return rc;
    if (rec_path && (rc = ef_check_writable_file(rec_path)) != 0) return rc;
    read_record(fap_path, &old);
    if ((rc = ef_temp_name(tf, sizeof tf, fap_path, "tmp", "")) != 0) goto done;
    if (ob) {
        if ((rc = ef_obs_check(obs_path, ob)) != 0) goto done; /* its errors name the user's file */
        if ((rc = ef_temp_name(po.tmp, sizeof po.tmp, obs_path, "tmp", "")) != 0) goto done;
        if ((rc = ef_obs_write(po.tmp, ob)) != 0) goto done;
        if ((rc = file_hash(po.tmp, hex)) != 0) goto done;
    }
    if (with_rec) {
        if ((rc = ef_temp_name(pr.tmp, sizeof pr.tmp, rec_path, "tmp", "")) != 0) goto done;
        if ((rc = ef_write_file_atomic(pr.tmp, rec, rec_len)) != 0) goto done;
        snprintf(rhex, sizeof rhex, "%016" PRIx64, fnv1a64(rec, rec_len));
        snprintf(note, sizeof note, RECORD " %s %s %s %s", leaf_of(obs_path), hex, leaf_of(rec_path), rhex);
    } else {
        snprintf(note, sizeof note, RECORD " %s %s", leaf_of(obs_path), hex);
    }
    if ((rc = ef_fap_write_note(tf, fs, note)) != 0) goto done;
    /* the old files stay reachable until the .fap is in, so a failed last rename can put the
     * old result back; the record first, then the CSV, then the .fap (the commit point) */
    if (with_rec && ((rc = part_stage_keep(&pr)) != 0 || (rc = part_rename_in(&pr)) != 0)) goto undo;
    if (ob && ((rc = part_stage_keep(&po)) != 0 || (rc = part_rename_in(&po)) != 0)) goto undo;
    if (rename(tf, fap_path) != 0) {
        rc = ef_error_set(EF_ERR_IO, "%s: cannot rename the new file in: %s", fap_path, strerror(errno));
        goto undo;
    }
    tf[0] = '\0';
    fsync_dir_of(fap_path);
    fsync_dir_of(obs_path);
    if (rec_path) fsync_dir_of(rec_path);
    if (!ob && ef_path_kind(obs_path) == 'f') {
        const int proof = old.found && !strcmp(old.leaf, leaf_of(obs_path));
        if ((rc = retire(obs_path, proof ? old.hex : NULL, stale)) != 0) goto done;
    }
    if (!with_rec && rec_path && ef_path_kind(rec_path) == 'f') {
        const int proof = old.found && old.rleaf[0] && !strcmp(old.rleaf, leaf_of(rec_path));
        if ((rc = retire(rec_path, proof ? old.rhex : NULL, NULL)) != 0) goto done;
    }
    goto done;
undo:
    part_undo(&po);
    part_undo(&pr);
done:
    if (tf[0]) unlink(tf);
    part_clean(&po);
    part_clean(&pr);
    return rc;
}
