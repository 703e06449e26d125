/* emofap core: resource caps checked before allocating for what a file claims.
 *
 * Images and video frames: width x height must not exceed EMOFAP_MAX_PIXELS (environment
 * variable, a positive integer; default 67108864 = 64 Mpixel, e.g. 8192 x 8192), and
 * width x height x channels must not exceed 4 x that. A file over the cap is refused with
 * EF_ERR_RANGE (exit 2) naming the file, its claimed size and the variable to raise. */
#ifndef EF_CORE_CAPS_H
#define EF_CORE_CAPS_H

#ifdef __cplusplus
extern "C" {
#endif

#define EF_DEFAULT_MAX_PIXELS 67108864LL

/* The pixel cap in force (EMOFAP_MAX_PIXELS or the default; an unparsable value: default). */
long long ef_max_pixels(void);

/* 0 if a width x height x channels image from path (for the message) fits the cap, else
 * EF_ERR_RANGE with the message set. Non-positive sizes are EF_ERR_FORMAT. */
int ef_check_pixels(const char *path, long long width, long long height, long long channels);

#ifdef __cplusplus
}
#endif
#endif
