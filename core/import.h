/* emofap core: corpus staging and the imports (CK+ trees, videos, image folders, Psychomorph
 * .tem files, CARMA ratings) — the workflows under `emofap import`, callable from the GUI.
 *
 * Every sequence is written into a staging folder CORPUS/seq/.import-XXXXXX/<id>/ and renamed
 * into place only when all of it was written; corpus.tsv is rewritten atomically last (the
 * commit). On any failure or kill the import is rolled back (by itself, or by the next import
 * or `info --clean`; core/import_stage.c), and the error message is the one of the failure.
 * --force replaces a sequence, but only the files the import wrote are removed: the rest
 * (traces, hand-corrected landmarks, notes) go to CORPUS/backup/<id>-<date>/. No I/O here knows an image library: frames go
 * through core/image.h's backend, videos through a caller-given frame source. */
#ifndef EF_CORE_IMPORT_H
#define EF_CORE_IMPORT_H

#include <stddef.h>
#include <stdint.h>

#include "core/corpus.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- staging (core/import_stage.c: the staging folder is the import's journal) ---- */
typedef struct EfImportStage EfImportStage;
/* Opens (or creates) the corpus at root and makes the staging folder. Refuses a path that is
 * not a folder, and a non-empty folder without corpus.tsv (EF_ERR_USAGE). NULL on error.
 * Finish with ef_import_stage_finish or ef_import_stage_abort (both free it). */
EfImportStage *ef_import_stage_open(const char *root);
EfCorpus *ef_import_stage_corpus(EfImportStage *st); /* owned by the stage */
/* stage/<id>[/name] into out. */
int ef_import_stage_path(const EfImportStage *st, const char *id, const char *name, char *out, size_t outsz);
/* Makes stage/<id>/frames and stage/<id>/landmarks. */
int ef_import_stage_make_seq(const EfImportStage *st, const char *id);
/* EF_ERR_USAGE if id is in the corpus (or has a folder) unless force. */
int ef_import_stage_check_new_id(const EfImportStage *st, const char *id, int force);
/* Moves stage/<id> to seq/<id> (replacing an old one) and records s in the corpus. */
int ef_import_stage_commit_seq(EfImportStage *st, const EfCorpusSeq *s);
/* Saves corpus.tsv, removes the staging folder, frees st. 0 or the error (then as abort). */
int ef_import_stage_finish(EfImportStage *st);
/* Rolls the import back (the sequences it moved into seq/ leave, the ones --force moved aside
 * come back), removes the staging folder and what the import created, keeps the current error
 * message, frees st. NULL is accepted. */
void ef_import_stage_abort(EfImportStage *st);

/* Recovers the imports of corpus root that were killed or failed before removing their staging
 * folder (seq/.import-* holding the import's marker; other names are never touched): rolled
 * forward when corpus.tsv holds all their rows, else back. Whatever the import did not write is
 * kept in root/backup/<id>-<date>/ (the warning says where). The caller holds the corpus lock.
 * *n_rolled (may be NULL): staging folders recovered; *ids / *n_ids (may be NULL; append, free
 * with ef_free_names): the ids of sequences rolled back. */
int ef_import_recover(const char *root, int *n_rolled, char ***ids, int *n_ids);
/* 1 if folder path is an import's staging folder (holds its marker, or is empty: killed before
 * it was marked). */
int ef_import_is_stage(const char *path);

/* ---- helpers ---- */
/* One frame into dst (a .png path): PNG files are decoded completely (a corrupt file is
 * refused here) and copied byte for byte; others are decoded and written as PNG (gray when
 * the three channels are equal). *width, *height get its size. */
int ef_import_frame(const char *src, const char *dst, int *width, int *height);
/* strcmp, except that runs of digits compare by value (img2.png before img10.png); total. */
int ef_import_natural_cmp(const char *a, const char *b);
/* seq meta.txt: fps= and source= (made absolute: realpath when it exists, else the working
 * folder prefixed), atomically. */
int ef_import_write_meta(const char *path, double fps, const char *source);

/* ---- the imports ---- */
typedef struct {
    const char *id, *emotion, *split; /* video/frames: the sequence (emotion "unknown", split "train" by default) */
    double fps;                       /* 0: not given */
    double test_fraction;             /* ck: share of subjects in test (default 0.2) */
    int force;                        /* replace what exists */
} EfImportOpts;
void ef_import_opts_default(EfImportOpts *o);

typedef struct {
    int n_seqs, n_test, n_landmarks;
    long n_frames;
    int width, height;
    double fps;
    double rated_seconds; /* carma: the span of the ratings */
    char path[4096];      /* carma: the trace written */
} EfImportReport;

/* A CK+ tree (cohn-kanade-images/, Landmarks/, Emotion/) into corpus; split by subject. */
int ef_import_ck(const char *ck_root, const char *corpus, const EfImportOpts *o, EfImportReport *rep);
/* The images of dir (ef_image_is_image_name; natural order; .pts beside them copied). */
int ef_import_frames(const char *dir, const char *corpus, const EfImportOpts *o, EfImportReport *rep);

/* A video as a frame source (the caller opens it, e.g. with adapters/cv.h). read_rgb fills
 * width*height*3 bytes and returns 1, 0 at the end, or a negative EF_ERR_*. */
typedef struct {
    const char *name; /* for messages and meta.txt */
    int width, height;
    double fps;       /* as the container reports it (<= 0: unknown) */
    int frame_hint;   /* announced frame count (may be wrong) */
    int (*read_rgb)(void *user, uint8_t *rgb);
    void *user;
} EfImportVideo;
int ef_import_video(const EfImportVideo *v, const char *corpus, const EfImportOpts *o, EfImportReport *rep);

/* Every .tem of dir -> out_dir/<name>.pts (68 points); all read and checked before any is
 * written; on failure the files written are removed (out_dir too if created). *n converted. */
int ef_import_tem(const char *dir, const char *out_dir, int force, int *n);
/* CARMA ratings (eval_path / act_path, either NULL) -> seq/<id>/trace.<rater>.csv sampled at
 * the sequence's frames (fps 0: the sequence's meta.txt). */
int ef_import_carma(const char *eval_path, const char *act_path, const char *corpus, const char *id,
                    const char *rater, double fps, int force, EfImportReport *rep);

#ifdef __cplusplus
}
#endif
#endif
