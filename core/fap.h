/* emofap core: MPEG-4 FAP files (.fap), as Xface and Greta read them.
 *
 *   2.1 <name> <fps> <nframes>          header
 *   then for every frame two lines:
 *   m1 m2 ... m68                        mask: 68 flags 0/1, one per FAP 1..68
 *   <frame> v_a v_b ...                  the frame number, then the value of each FAP whose
 *                                        flag is 1, in FAP order; integers in FAPU units
 * Frame numbers in the file are 0-based (as Xface writes them); the parser accepts any first
 * frame number and requires the following ones to be consecutive. Lines starting with '#'
 * are comments (Xface skips them). FAPs 1 (viseme) and 2 (expression) are high-level and carry
 * several values each: their mask flags must be 0 (parser and writer refuse them). */
#ifndef EF_CORE_FAP_H
#define EF_CORE_FAP_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define EF_FAP_COUNT 68   /* FAPs 1..68; FAP 1 (viseme) and 2 (expression) are high-level */

typedef struct {
    char name[128];        /* sequence name (no blanks) */
    double fps;
    int n_frames;
    unsigned char *mask;   /* n_frames * 68: mask[t*68 + (fap_id-1)] in {0,1} */
    int *value;            /* n_frames * 68: value[t*68 + (fap_id-1)], 0 where masked off */
} EfFapSeq;

/* New sequence, all masks 0. name is copied (blanks replaced by '_'). Caller frees. */
EfFapSeq *ef_fap_new(int n_frames, double fps, const char *name);
void ef_fap_free(EfFapSeq *f);

/* Strict parse (header, 68 flags, value count equal to the flags set, integers within
 * +-100000, consecutive frame numbers, frame count as in the header). Errors name path:line.
 * *out caller-owned. */
int ef_fap_parse(const char *text, size_t len, const char *path, EfFapSeq **out);
int ef_fap_read(const char *path, EfFapSeq **out);
/* Atomic write. The fps is written as a whole number when it is one (Xface and Greta read it
 * so), else with %.17g. Refuses FAP 1/2 flags and values beyond +-100000 (EF_ERR_RANGE). */
int ef_fap_write(const char *path, const EfFapSeq *f);
/* The same with the comment line "# <note>" after the last frame (note: one line; NULL: none).
 * core/fapobs.h writes the pair record so. */
int ef_fap_write_note(const char *path, const EfFapSeq *f, const char *note);

#define EF_FAP_MAX_ABS 100000 /* the largest |value| the parser and the writer accept */

/* The one FAP rounding rule: a value in FAPU (double) -> the integer stored in a .fap file.
 * Clamped to +-EF_FAP_MAX_ABS first (a wild value cannot overflow the int), then rounded to
 * nearest with halves away from zero (lround); NaN gives 0. */
int ef_fap_quantize(double v);
/* The clamp of that rule without the rounding (a FAP value kept fractional, e.g. in an
 * observation file): v limited to +-EF_FAP_MAX_ABS; NaN stays NaN. */
double ef_fap_clamp(double v);

/* The 12 FAPs of Table I (core/obs.h order, ef_obs_fap_ids) of frame t: out[k] = the value, 0
 * where the mask is off. t must be in [0, n_frames). */
void ef_fap_get12(const EfFapSeq *f, int t, double out[12]);
/* The same with `missing` where the mask is off (NAN: a FAP the file does not have). */
void ef_fap_get12_or(const EfFapSeq *f, int t, double missing, double out[12]);
/* Sets the 12 FAPs of frame t (mask on, values through ef_fap_quantize). */
void ef_fap_set12(EfFapSeq *f, int t, const double v[12]);

#ifdef __cplusplus
}
#endif
#endif
