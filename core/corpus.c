#include "core/corpus.h"

#include <ctype.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/log.h"
#include "core/suggest.h"
#include "core/textio.h"
#include "core/trace.h"

#define CORPUS_MAX_BYTES (64u << 20)
#define CORPUS_MAX_SEQS 1000000
#define CORPUS_MAX_FRAMES 100000000L

static const char *k_header = "id\temotion\tsplit\tn_frames";

struct EfCorpus {
    char *root;
    EfCorpusSeq *seq; /* sorted by id (strcmp) */
    int n, cap;
};

int ef_corpus_valid_id(const char *id)
{
    if (!id || !*id) return 0;
    size_t n = strlen(id);
    if (n >= sizeof(((EfCorpusSeq *)0)->id)) return 0;
    /* hidden names are emofap's own in seq/ (.import-*, .X.new-*, .lock): an id may not look
     * like one, or `info --clean` would take the sequence for a leftover */
    if (id[0] == '.') return 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)id[i];
        if (!(isalnum(c) || c == '_' || c == '.' || c == '-')) return 0;
    }
    return 1;
}

static int valid_emotion(const char *e)
{
    size_t n = strlen(e);
    if (n == 0 || n >= sizeof(((EfCorpusSeq *)0)->emotion)) return 0;
    for (size_t i = 0; i < n; i++)
        if (!((e[i] >= 'a' && e[i] <= 'z') || e[i] == '_')) return 0;
    return 1;
}

int ef_corpus_known_emotion(const char *e)
{
    static const char *const k[] = {"neutral", "anger", "contempt", "disgust", "fear",
                                    "happy",   "sadness", "surprise", "unknown"};
    for (size_t i = 0; e && i < sizeof k / sizeof k[0]; i++)
        if (!strcmp(e, k[i])) return 1;
    return 0;
}

static int valid_split(const char *s) { return !strcmp(s, "train") || !strcmp(s, "test"); }

static int check_seq(const EfCorpusSeq *s)
{
    if (!ef_corpus_valid_id(s->id)) return ef_error_set(EF_ERR_RANGE, "invalid sequence id '%s' (expected [A-Za-z0-9_.-]+, not starting with '.')", s->id);
    if (!valid_emotion(s->emotion)) return ef_error_set(EF_ERR_RANGE, "invalid emotion '%s' (expected a word of [a-z_])", s->emotion);
    if (!valid_split(s->split)) return ef_error_set(EF_ERR_RANGE, "invalid split '%s' (expected train or test)", s->split);
    if (s->n_frames < 0 || s->n_frames > CORPUS_MAX_FRAMES)
        return ef_error_set(EF_ERR_RANGE, "n_frames %d out of range 0..%ld", s->n_frames, CORPUS_MAX_FRAMES);
    return 0;
}

static EfCorpus *corpus_alloc(const char *root)
{
    EfCorpus *c = ef_calloc(1, sizeof *c);
    if (!c) return NULL;
    size_t n = strlen(root);
    while (n > 1 && root[n - 1] == '/') n--;
    c->root = ef_malloc(n + 1);
    if (!c->root) {
        free(c);
        return NULL;
    }
    memcpy(c->root, root, n);
    c->root[n] = '\0';
    return c;
}

void ef_corpus_free(EfCorpus *c)
{
    if (!c) return;
    free(c->root);
    free(c->seq);
    free(c);
}

/* Binary search: index of id, or -(insertion point) - 1. */
static int locate(const EfCorpus *c, const char *id)
{
    int lo = 0, hi = c->n;
    while (lo < hi) {
        int mid = lo + (hi - lo) / 2;
        int d = strcmp(c->seq[mid].id, id);
        if (d == 0) return mid;
        if (d < 0) lo = mid + 1;
        else hi = mid;
    }
    return -lo - 1;
}

int ef_corpus_put(EfCorpus *c, const EfCorpusSeq *s)
{
    int rc = check_seq(s);
    if (rc) return rc;
    int i = locate(c, s->id);
    if (i >= 0) {
        c->seq[i] = *s;
        return 0;
    }
    if (c->n >= CORPUS_MAX_SEQS) return ef_error_set(EF_ERR_RANGE, "corpus: more than %d sequences", CORPUS_MAX_SEQS);
    EfCorpusSeq *ns = ef_grow_array(c->seq, &c->cap, c->n + 1, sizeof *ns, 64);
    if (!ns) return EF_ERR_NOMEM;
    c->seq = ns;
    int at = -i - 1;
    memmove(c->seq + at + 1, c->seq + at, (size_t)(c->n - at) * sizeof *c->seq);
    c->seq[at] = *s;
    c->n++;
    return 0;
}

int ef_corpus_remove(EfCorpus *c, const char *id)
{
    const int i = ef_corpus_lookup(c, id);
    if (i < 0) return i;
    memmove(c->seq + i, c->seq + i + 1, (size_t)(c->n - i - 1) * sizeof *c->seq);
    c->n--;
    return 0;
}

/* Parses corpus.tsv text into c (which must be empty). */
static int corpus_parse(EfCorpus *c, char *buf, size_t len, const char *path)
{
    EfLines r;
    char *line, *f[6];
    int rc = ef_lines_init(&r, buf, len, path);
    if (rc) return rc;
    line = ef_lines_next_nonblank(&r);
    if (!line) return ef_error_set(EF_ERR_FORMAT, "%s:1: empty file, expected the header 'id<TAB>emotion<TAB>split<TAB>n_frames'", path);
    /* a UTF-8 byte-order mark (spreadsheet exports) is accepted, as in trace CSVs; rewritten without it */
    if ((unsigned char)line[0] == 0xEF && (unsigned char)line[1] == 0xBB && (unsigned char)line[2] == 0xBF) line += 3;
    if (strcmp(ef_trim(line), k_header) != 0)
        return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected the header 'id<TAB>emotion<TAB>split<TAB>n_frames'", path, r.line);
    while ((line = ef_lines_next_nonblank(&r)) != NULL) {
        int nf = ef_split(line, '\t', f, 6);
        if (nf != 4)
            return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 4 tab-separated columns (id emotion split n_frames), got %d",
                                path, r.line, nf);
        EfCorpusSeq s;
        memset(&s, 0, sizeof s);
        if (!ef_corpus_valid_id(f[0]))
            return ef_error_set(EF_ERR_FORMAT, "%s:%d: column 1: expected a sequence id [A-Za-z0-9_.-]+ (<128 chars, not starting with '.'), got '%s'",
                                path, r.line, f[0]);
        if (!valid_emotion(f[1]))
            return ef_error_set(EF_ERR_FORMAT, "%s:%d: column 2: expected an emotion word [a-z_]+, got '%s'", path, r.line, f[1]);
        if (!valid_split(f[2]))
            return ef_error_set(EF_ERR_FORMAT, "%s:%d: column 3: expected 'train' or 'test', got '%s'", path, r.line, f[2]);
        long nfr;
        if (!ef_parse_int(f[3], &nfr) || nfr < 0 || nfr > CORPUS_MAX_FRAMES)
            return ef_error_set(EF_ERR_FORMAT, "%s:%d: column 4: expected a frame count 0..%ld, got '%s'", path, r.line,
                                CORPUS_MAX_FRAMES, f[3]);
        if (locate(c, f[0]) >= 0) return ef_error_set(EF_ERR_FORMAT, "%s:%d: duplicate id '%s'", path, r.line, f[0]);
        snprintf(s.id, sizeof s.id, "%s", f[0]);
        snprintf(s.emotion, sizeof s.emotion, "%s", f[1]);
        snprintf(s.split, sizeof s.split, "%s", f[2]);
        s.n_frames = (int)nfr;
        if ((rc = ef_corpus_put(c, &s)) != 0) return rc;
    }
    return 0;
}

int ef_corpus_parse_tsv(const char *text, size_t len, const char *path, EfCorpus **out)
{
    *out = NULL;
    EfCorpus *c = corpus_alloc(".");
    char *buf = ef_malloc(len + 1);
    int rc = EF_ERR_NOMEM;
    if (c && buf) {
        memcpy(buf, text, len);
        buf[len] = '\0';
        rc = corpus_parse(c, buf, len, path);
    }
    free(buf);
    if (rc) ef_corpus_free(c);
    else *out = c;
    return rc;
}

EfCorpus *ef_corpus_open(const char *root)
{
    char path[4096];
    if (ef_path_join(path, sizeof path, root, "corpus.tsv") != 0) return NULL;
    if (!ef_is_file(path)) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: not a corpus (no corpus.tsv)", root);
        return NULL;
    }
    size_t len;
    char *text = ef_read_file(path, CORPUS_MAX_BYTES, &len);
    if (!text) return NULL;
    EfCorpus *c = corpus_alloc(root);
    if (!c) {
        free(text);
        return NULL;
    }
    int rc = corpus_parse(c, text, len, path);
    free(text);
    if (rc) {
        ef_corpus_free(c);
        return NULL;
    }
    return c;
}

EfCorpus *ef_corpus_create(const char *root)
{
    char path[4096];
    if (ef_path_join(path, sizeof path, root, "corpus.tsv") != 0) return NULL;
    if (ef_is_file(path)) return ef_corpus_open(root);
    if (ef_mkdirs(root) != 0) return NULL;
    EfCorpus *c = corpus_alloc(root);
    if (!c) return NULL;
    char seqdir[4096];
    if (ef_path_join(seqdir, sizeof seqdir, root, "seq") != 0 || ef_mkdirs(seqdir) != 0 || ef_corpus_save(c) != 0) {
        ef_corpus_free(c);
        return NULL;
    }
    return c;
}

const char *ef_corpus_root(const EfCorpus *c) { return c->root; }
int ef_corpus_count(const EfCorpus *c) { return c->n; }
const EfCorpusSeq *ef_corpus_seq(const EfCorpus *c, int i) { return (i >= 0 && i < c->n) ? &c->seq[i] : NULL; }

int ef_corpus_find(const EfCorpus *c, const char *id)
{
    int i = locate(c, id);
    return i >= 0 ? i : -1;
}

int ef_corpus_lookup(const EfCorpus *c, const char *id)
{
    const int i = ef_corpus_find(c, id);
    if (i >= 0) return i;
    const char **ids = ef_malloc_array((size_t)(c->n > 0 ? c->n : 1), sizeof *ids);
    if (!ids) return EF_ERR_NOMEM;
    for (int k = 0; k < c->n; k++) ids[k] = c->seq[k].id;
    char alt[512];
    ef_suggest(id, ids, c->n, "sequences", alt, sizeof alt);
    free(ids);
    return ef_error_set(EF_ERR_NOTFOUND, "%s: no sequence '%s' in corpus.tsv (%s)", c->root, id, alt);
}

int ef_corpus_select(const EfCorpus *c, const char *const *ids, int n, int **idx, int *count)
{
    *idx = NULL;
    *count = 0;
    const int cap = n > 0 ? n : c->n;
    int *out = ef_malloc_array((size_t)(cap > 0 ? cap : 1), sizeof *out), k = 0;
    if (!out) return EF_ERR_NOMEM;
    for (int i = 0; i < cap; i++) {
        const int at = n > 0 ? ef_corpus_lookup(c, ids[i]) : i;
        if (at < 0) {
            free(out);
            return at;
        }
        int dup = 0;
        for (int j = 0; j < k && !dup; j++) dup = out[j] == at;
        if (!dup) out[k++] = at;
    }
    *idx = out;
    *count = k;
    return 0;
}

int ef_corpus_save(const EfCorpus *c)
{
    char path[4096];
    int rc = ef_path_join(path, sizeof path, c->root, "corpus.tsv");
    if (rc) return rc;
    EfAtomicFile *f = ef_atomic_open(path);
    if (!f) return ef_error_code();
    FILE *fp = ef_atomic_stream(f);
    fprintf(fp, "%s\n", k_header);
    for (int i = 0; i < c->n; i++)
        fprintf(fp, "%s\t%s\t%s\t%d\n", c->seq[i].id, c->seq[i].emotion, c->seq[i].split, c->seq[i].n_frames);
    return ef_atomic_commit(f);
}

int ef_corpus_seq_path(const EfCorpus *c, const char *id, const char *name, char *out, size_t outsz)
{
    if (!ef_corpus_valid_id(id)) return ef_error_set(EF_ERR_RANGE, "invalid sequence id '%s'", id);
    int w = name ? snprintf(out, outsz, "%s/seq/%s/%s", c->root, id, name) : snprintf(out, outsz, "%s/seq/%s", c->root, id);
    if (w < 0 || (size_t)w >= outsz) return ef_error_set(EF_ERR_RANGE, "path too long for sequence '%s'", id);
    return 0;
}

int ef_corpus_make_seq_dirs(const EfCorpus *c, const char *id)
{
    char p[4096];
    int rc;
    if ((rc = ef_corpus_seq_path(c, id, "frames", p, sizeof p)) != 0 || (rc = ef_mkdirs(p)) != 0) return rc;
    if ((rc = ef_corpus_seq_path(c, id, "landmarks", p, sizeof p)) != 0 || (rc = ef_mkdirs(p)) != 0) return rc;
    return 0;
}

uint32_t ef_corpus_fnv1a32(const char *s, size_t n)
{
    uint32_t h = 2166136261u;
    for (size_t i = 0; i < n; i++) {
        h ^= (unsigned char)s[i];
        h *= 16777619u;
    }
    return h;
}

int ef_corpus_subject_is_test(const char *id, double test_fraction)
{
    const char *us = strchr(id, '_');
    size_t n = us ? (size_t)(us - id) : strlen(id);
    uint32_t h = ef_corpus_fnv1a32(id, n);
    return (double)(h % 1000u) < test_fraction * 1000.0;
}

void ef_corpus_split_by_subject(EfCorpus *c, double test_fraction)
{
    for (int i = 0; i < c->n; i++)
        snprintf(c->seq[i].split, sizeof c->seq[i].split, "%s",
                 ef_corpus_subject_is_test(c->seq[i].id, test_fraction) ? "test" : "train");
}

/* files in dir ending in suffix (NULL: images); 0 for a missing folder */
static int count_files(const char *dir, const char *suffix)
{
    char **names = NULL;
    int n = 0, k = 0;
    if (!ef_is_dir(dir) || ef_list_dir(dir, suffix, &names, &n) != 0) {
        ef_error_clear();
        return 0;
    }
    for (int i = 0; i < n; i++) k += suffix || ef_image_is_image_name(names[i]);
    ef_free_names(names, n);
    return k;
}

int ef_corpus_seq_status(const EfCorpus *c, const char *id, EfCorpusSeqStatus *st)
{
    char dir[4096], sub[4200];
    memset(st, 0, sizeof *st);
    int rc = ef_corpus_seq_path(c, id, NULL, dir, sizeof dir);
    if (rc) return rc;
    st->fps = ef_corpus_seq_fps(c, id);
    if (!ef_is_dir(dir)) return 0;
    char **raters = NULL;
    int n = 0;
    if (ef_trace_list_raters(dir, &raters, &n) == 0)
        for (int i = 0; i < n && st->n_raters < EF_CORPUS_MAX_RATERS; i++)
            snprintf(st->raters[st->n_raters++], sizeof st->raters[0], "%s", raters[i]);
    else ef_error_clear();
    ef_free_names(raters, n);
    snprintf(sub, sizeof sub, "%s/frames", dir);
    st->n_frames_on_disk = count_files(sub, NULL);
    snprintf(sub, sizeof sub, "%s/landmarks", dir);
    st->n_landmarks = count_files(sub, ".pts");
    snprintf(sub, sizeof sub, "%s/faps.fap", dir);
    st->has_faps = ef_is_file(sub);
    snprintf(sub, sizeof sub, "%s/%s", dir, EF_CORPUS_FAPS_STALE);
    st->faps_stale = st->has_faps && ef_is_file(sub);
    snprintf(sub, sizeof sub, "%s/obs.csv", dir);
    st->has_obs = ef_is_file(sub);
    return 0;
}

/* Reads seq/<id>/meta.txt's value of key into val (trimmed); 1 if found, 0 if not (absent file
 * or key). Bad lines are the caller's to judge. */
int ef_corpus_seq_meta(const EfCorpus *c, const char *id, const char *key, char *val, size_t size, char *path,
                       size_t path_size, int *line_no)
{
    char p[4096];
    if (ef_corpus_seq_path(c, id, "meta.txt", p, sizeof p) != 0 || !ef_is_file(p)) {
        ef_error_clear();
        return 0;
    }
    if (path) snprintf(path, path_size, "%s", p);
    size_t len;
    char *text = ef_read_file(p, 1u << 20, &len);
    if (!text) {
        ef_error_clear();
        return 0;
    }
    const size_t kl = strlen(key);
    int found = 0;
    EfLines r;
    if (ef_lines_init(&r, text, len, p) == 0) {
        char *line;
        while ((line = ef_lines_next_nonblank(&r)) != NULL) {
            line = ef_trim(line);
            if (strncmp(line, key, kl) == 0 && line[kl] == '=') {
                snprintf(val, size, "%s", ef_trim(line + kl + 1));
                if (line_no) *line_no = r.line;
                found = 1; /* the last one counts */
            }
        }
    }
    free(text);
    return found;
}

double ef_corpus_seq_fps(const EfCorpus *c, const char *id)
{
    char v[64], p[4096];
    int line = 0;
    if (!ef_corpus_seq_meta(c, id, "fps", v, sizeof v, p, sizeof p, &line)) return 25.0;
    double fps;
    if (ef_parse_double(v, &fps) && fps > 0 && fps <= 1000) return fps;
    ef_log_warn("%s:%d: bad fps '%s', using 25", p, line, v);
    return 25.0;
}

int ef_corpus_seq_neutral(const EfCorpus *c, const char *id, int *frame)
{
    char v[64], p[4096];
    int line = 0;
    long f;
    *frame = 0;
    if (!ef_corpus_seq_meta(c, id, "neutral", v, sizeof v, p, sizeof p, &line)) return 0;
    if (!ef_parse_int(v, &f) || f < 1 || f > 10000000)
        return ef_error_set(EF_ERR_FORMAT, "%s:%d: neutral=%s is not a frame number (1-based)", p, line, v);
    *frame = (int)f;
    return 0;
}

int ef_corpus_seq_set_meta(const EfCorpus *c, const char *id, const char *key, const char *value)
{
    char p[4096];
    int rc;
    if ((rc = ef_corpus_seq_path(c, id, "meta.txt", p, sizeof p)) != 0) return rc;
    size_t len = 0;
    char *text = ef_is_file(p) ? ef_read_file(p, 1u << 20, &len) : NULL;
    if (ef_is_file(p) && !text) return ef_error_code();
    EfAtomicFile *f = ef_atomic_open(p);
    if (!f) {
        free(text);
        return ef_error_code();
    }
    FILE *o = ef_atomic_stream(f);
    const size_t kl = strlen(key);
    for (size_t i = 0; text && i < len;) { /* every other line as it was */
        size_t e = i;
        while (e < len && text[e] != '\n') e++;
        const char *l = text + i;
        while (l < text + e && (*l == ' ' || *l == '\t')) l++;
        if (!((size_t)(text + e - l) > kl && strncmp(l, key, kl) == 0 && l[kl] == '=')) fprintf(o, "%.*s\n", (int)(e - i), text + i);
        i = e + 1;
    }
    if (value) fprintf(o, "%s=%s\n", key, value);
    free(text);
    return ef_atomic_commit(f);
}
