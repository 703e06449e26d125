/* emofap core: strict text parsing helpers shared by every file-format parser.
 *
 * EfLines walks an in-memory text buffer line by line (LF or CRLF), counting line numbers
 * so that parsers can report "path:line: expected ...". Number parsers accept only a
 * complete, finite number (no trailing junk, no NaN/inf, no overflow). */
#ifndef EF_CORE_TEXTIO_H
#define EF_CORE_TEXTIO_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    char *buf;    /* the text; lines are NUL-terminated in place as they are read */
    size_t len;
    size_t pos;
    int line;     /* 1-based number of the line last returned */
} EfLines;

/* Starts reading buf (len bytes, writable: line ends are overwritten). Rejects text that
 * contains NUL bytes (binary garbage) with EF_ERR_FORMAT naming path. */
int ef_lines_init(EfLines *r, char *buf, size_t len, const char *path);
/* The prologue of every parser: copies text (len bytes) into a new NUL-terminated buffer and
 * starts reading it. Returns the buffer (caller frees it after the parse) or NULL with the
 * error set (EF_ERR_NOMEM, or EF_ERR_FORMAT for NUL bytes). */
char *ef_lines_copy(EfLines *r, const char *text, size_t len, const char *path);
/* The first non-blank line, or NULL with EF_ERR_FORMAT "path:1: empty file, expected <what>". */
char *ef_lines_first(EfLines *r, const char *path, const char *what);
/* Next line without its line end, or NULL at the end of the text. */
char *ef_lines_next(EfLines *r);
/* Next line that is not blank (whitespace only), or NULL. */
char *ef_lines_next_nonblank(EfLines *r);
/* Next line that is neither blank nor a '#' comment, trimmed (ef_trim), or NULL: the content
 * lines of the formats that allow comments (.fap, .fapmap, fapmap pair lists). */
char *ef_lines_next_content(EfLines *r);

/* Strict parsers: the whole of s (leading/trailing blanks allowed) must be the number.
 * Return 1 on success, 0 otherwise. Doubles must be finite. */
int ef_parse_double(const char *s, double *out);
int ef_parse_int(const char *s, long *out);

/* A name for each value of an enum (an option's choices), in the order a message lists them. */
typedef struct {
    const char *name;
    int value;
} EfName;

/* The value named name among names[0..n) into *value; else (name NULL too) EF_ERR_USAGE
 * "unknown WHAT 'name' (expected a, b or c)", every name in the table's order. */
int ef_name_parse(const char *name, const EfName *names, int n, const char *what, int *value);
/* The name of value among names[0..n), or "?" when none has it. */
const char *ef_name_of(const EfName *names, int n, int value);

/* Splits s in place at sep (e.g. ',' or '\t'), or at runs of blanks when sep == ' ';
 * stores up to max field pointers; returns the number of fields found (which may exceed max:
 * then only the first max are stored). Fields are trimmed of surrounding blanks. */
int ef_split(char *s, char sep, char **fields, int max);

/* ---- a headed CSV table (the row loop of every CSV format: obs, trace) ----
 *
 *     EfCsv c;
 *     if ((rc = ef_csv_open(&c, text, len, path, "frame,time,evaluation,activation")) != 0) return rc;
 *     while ((rc = ef_csv_next(&c, 4, "4 columns 'frame,time,evaluation,activation'")) == 1) { c.f[0] ... }
 *     ... rc < 0: error (message names path:line); c.n_rows == 0: no rows
 *     ef_csv_close(&c);
 */
#define EF_CSV_MAX_COLS 32
typedef struct {
    EfLines r;
    char *buf;               /* owned copy of the text */
    const char *path;
    char *f[EF_CSV_MAX_COLS]; /* the current row's fields (trimmed) */
    int n_rows;               /* rows returned so far */
} EfCsv;
/* Copies the text, checks that the first non-blank line is exactly header. Errors:
 * "path:1: empty file, expected the header '...'", "path:N: expected the header '...'". */
int ef_csv_open(EfCsv *c, const char *text, size_t len, const char *path, const char *header);
/* The same over a buffer the caller owns and lets the reader modify (NUL-terminated, len
 * bytes): no copy, for large files read whole (ef_obs_read). */
int ef_csv_open_buf(EfCsv *c, char *text, size_t len, const char *path, const char *header);
/* Goes on reading rows from the next block of a file read in blocks (whole lines; the caller's
 * buffer, as ef_csv_open_buf), line numbers and the row count carried on. */
int ef_csv_continue(EfCsv *c, char *text, size_t len);
/* The next non-blank row split at ',': 1 (fields in c->f), 0 at the end, or EF_ERR_FORMAT
 * "path:N: expected <what>, got M" when it does not have ncols columns. */
int ef_csv_next(EfCsv *c, int ncols, const char *what);
/* EF_ERR_FORMAT "path:N: no rows after the header" when no row was read, else 0. */
int ef_csv_check_rows(const EfCsv *c);
void ef_csv_close(EfCsv *c);

/* Trims leading and trailing whitespace in place; returns s advanced past leading blanks. */
char *ef_trim(char *s);

#ifdef __cplusplus
}
#endif
#endif
