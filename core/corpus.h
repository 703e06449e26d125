/* emofap core: the corpus folder.
 *   CORPUS/corpus.tsv             header "id\temotion\tsplit\tn_frames", one row per sequence
 *   CORPUS/seq/<id>/frames/       NNNNNN.png (1-based, 6 digits) or any image OIIO reads
 *   CORPUS/seq/<id>/landmarks/    NNNNNN.pts, and NNNNNN.fit (tracker fit quality)
 *   CORPUS/seq/<id>/trace.<rater>.csv, faps.fap, obs.csv, meta.txt (fps=, source=, neutral=)
 * Sequence ids: [A-Za-z0-9_.-]+, not starting with '.' (hidden names in seq/ are emofap's
 * staging folders). Emotions: neutral anger contempt disgust fear happy sadness
 * surprise unknown (or any [a-z_]+ word). Split: train | test. */
#ifndef EF_CORE_CORPUS_H
#define EF_CORE_CORPUS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct EfCorpus EfCorpus;

typedef struct {
    char id[128];
    char emotion[32];
    char split[16];
    int n_frames;
} EfCorpusSeq;

/* Creates an empty corpus folder (with corpus.tsv) or opens an existing one. NULL on error. */
EfCorpus *ef_corpus_create(const char *root);
/* Opens an existing corpus; EF_ERR_NOTFOUND if root/corpus.tsv is missing, EF_ERR_FORMAT
 * (path:line) if it is malformed. */
EfCorpus *ef_corpus_open(const char *root);
void ef_corpus_free(EfCorpus *c);

const char *ef_corpus_root(const EfCorpus *c);
int ef_corpus_count(const EfCorpus *c);
/* i-th sequence (0 <= i < count); pointer valid until the corpus is changed or freed. */
const EfCorpusSeq *ef_corpus_seq(const EfCorpus *c, int i);
/* Index of id, or -1. */
int ef_corpus_find(const EfCorpus *c, const char *id);
/* Index of id, or EF_ERR_NOTFOUND with the one message for a sequence that is not there:
 * "ROOT: no sequence 'ID' in corpus.tsv (nearest: ...)" (the ids core/suggest.h offers). */
int ef_corpus_lookup(const EfCorpus *c, const char *id);
/* The sequences a command works on: the n ids given (each as ef_corpus_lookup; an id given
 * twice counts once), in that order, or every sequence in corpus order when n is 0. *idx gets
 * *count indices (caller frees). Returns 0 or the lookup's error (nothing allocated). */
int ef_corpus_select(const EfCorpus *c, const char *const *ids, int n, int **idx, int *count);
/* Adds or replaces (same id) a sequence in memory; call ef_corpus_save to write corpus.tsv. */
int ef_corpus_put(EfCorpus *c, const EfCorpusSeq *s);
int ef_corpus_remove(EfCorpus *c, const char *id);
/* Writes corpus.tsv atomically. */
int ef_corpus_save(const EfCorpus *c);

/* Path helpers: out = root/seq/<id>[/<name>]. name may be NULL. EF_ERR_RANGE if too long. */
int ef_corpus_seq_path(const EfCorpus *c, const char *id, const char *name, char *out, size_t outsz);
/* Creates root/seq/<id>/ and its frames/ and landmarks/ folders. */
int ef_corpus_make_seq_dirs(const EfCorpus *c, const char *id);

/* Deterministic train/test split by subject: subject = id up to the first '_' (CK+ "S005_001"
 * -> "S005"); a subject goes to test when a hash of its name (FNV-1a 32) mod 1000 <
 * test_fraction*1000. Every sequence of one subject is in the same split. Sets split on all. */
void ef_corpus_split_by_subject(EfCorpus *c, double test_fraction);

/* 1 if id is a valid sequence id ([A-Za-z0-9_.-]+, < 128 characters, no leading '.'). */
int ef_corpus_valid_id(const char *id);

/* The emotion labels a command accepts from the user (import --emotion): CK+'s seven and
 * neutral, plus "unknown" (not labelled; never trained). One list for the whole program. */
#define EF_CORPUS_EMOTIONS "neutral, anger, contempt, disgust, fear, happy, sadness, surprise, unknown"
/* 1 if e is one of EF_CORPUS_EMOTIONS, else 0. */
int ef_corpus_known_emotion(const char *e);

/* seq/<id>/faps.stale: faps.fap is older than the landmarks (fapgen could not recompute it; the
 * file holds why). */
#define EF_CORPUS_FAPS_STALE "faps.stale"

/* Per-sequence metadata (meta.txt, "key=value" lines): fps (default 25 when absent). */
double ef_corpus_seq_fps(const EfCorpus *c, const char *id);
/* The value of key in seq/<id>/meta.txt into val (the last such line); 1 if found, 0 if not.
 * path / line_no (may be NULL) get the file and the line, for messages. */
int ef_corpus_seq_meta(const EfCorpus *c, const char *id, const char *key, char *val, size_t size, char *path,
                       size_t path_size, int *line_no);
/* The neutral frame the user marked ("neutral=N", 1-based; fapgen/neutral.h): *frame = N, or
 * 0 when none is marked. Returns 0, or EF_ERR_FORMAT naming meta.txt:line for a bad value. */
int ef_corpus_seq_neutral(const EfCorpus *c, const char *id, int *frame);
/* Sets key=value in seq/<id>/meta.txt (value NULL: removes the key), keeping the other lines,
 * atomically. Returns 0 or an I/O error. */
int ef_corpus_seq_set_meta(const EfCorpus *c, const char *id, const char *key, const char *value);

/* What a sequence has on disk: the one answer `emofap info` and the annotator's browser show. */
#define EF_CORPUS_MAX_RATERS 16
typedef struct {
    int n_raters;
    char raters[EF_CORPUS_MAX_RATERS][64]; /* of seq/<id>/trace.<rater>.csv, sorted (the first 16) */
    int n_frames_on_disk;                  /* image files in frames/ */
    int n_landmarks;                       /* .pts files in landmarks/ */
    int has_faps;                          /* faps.fap exists */
    int faps_stale;                        /* ... and faps.stale beside it (EF_CORPUS_FAPS_STALE) */
    int has_obs;                           /* obs.csv exists */
    double fps;                            /* ef_corpus_seq_fps */
} EfCorpusSeqStatus;
/* Fills *st for sequence id of c by looking at its folder (a missing folder: all 0). Returns
 * 0 or EF_ERR_RANGE (a path too long). */
int ef_corpus_seq_status(const EfCorpus *c, const char *id, EfCorpusSeqStatus *st);

/* Parses corpus.tsv text (for tests and the fuzz target) into a corpus whose root is ".".
 * Strict: exact header, 4 tab-separated columns, valid id/emotion/split, no duplicates.
 * Errors name path:line. *out caller-owned (ef_corpus_free). */
int ef_corpus_parse_tsv(const char *text, size_t len, const char *path, EfCorpus **out);

/* FNV-1a 32-bit hash of n bytes of s (the split hash). */
uint32_t ef_corpus_fnv1a32(const char *s, size_t n);
/* 1 if the subject of id (up to the first '_') falls in the test split for test_fraction. */
int ef_corpus_subject_is_test(const char *id, double test_fraction);

#ifdef __cplusplus
}
#endif
#endif
