/* emofap annotator: frames of one sequence decoded ahead on a thread.
 *
 * The player lists the images of a frames folder (any format OIIO reads, sorted by name) and
 * a worker thread decodes the frames around the playback position into a small cache, ahead
 * in the play direction. The GUI asks for a frame without blocking and shows the last one it
 * has until the wanted one is ready. No GL. */
#ifndef EF_ANNOTATOR_PLAYER_H
#define EF_ANNOTATOR_PLAYER_H

#include "core/image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct EfPlayer EfPlayer;

/* Opens frames_dir (RGB decoding) and starts the worker. ahead: frames decoded ahead of the
 * position (default 24 when <= 0). NULL if the folder has no image (EF_ERR_NOTFOUND). */
EfPlayer *ef_player_new(const char *frames_dir, int ahead);
/* Stops the worker and frees everything. Accepts NULL. */
void ef_player_free(EfPlayer *p);

int ef_player_count(const EfPlayer *p);
/* File name of frame i (0-based). */
const char *ef_player_name(const EfPlayer *p, int i);
/* Tells the worker where playback is (frame i, 0-based) and its direction (+1 / -1). */
void ef_player_seek(EfPlayer *p, int i, int dir);
/* Frame i if decoded, else NULL (non-blocking). The image stays valid until
 * ef_player_release() — call it once per successful acquire, in the same frame. */
const EfImage *ef_player_acquire(EfPlayer *p, int i);
/* Like acquire but waits up to timeout_ms for the worker. */
const EfImage *ef_player_acquire_wait(EfPlayer *p, int i, int timeout_ms);
void ef_player_release(EfPlayer *p, const EfImage *img);
/* Decoding statistics: frames decoded, mean CPU milliseconds per decode (worker thread
 * CPU time, independent of the machine's load), failures. */
void ef_player_stats(const EfPlayer *p, long *decoded, double *mean_ms, long *failed);

#ifdef __cplusplus
}
#endif
#endif
