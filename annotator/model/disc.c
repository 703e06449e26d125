/* emofap annotator: the Feeltrace disc (see disc.h). */
#include "annotator/model/disc.h"

#include <math.h>

/* Angles (degrees, counter-clockwise from +evaluation) and radii of the words. Positions
 * follow the Feeltrace display: Whissell's words placed by their evaluation/activation
 * direction, inside the rim so that the labels stay readable. */
static const EfDiscWord k_words[] = {
    {"excited", 0.38, 0.80},    {"delighted", 0.68, 0.58}, {"happy", 0.84, 0.30},
    {"pleased", 0.86, 0.12},    {"content", 0.80, -0.35},  {"relaxed", 0.55, -0.66},
    {"serene", 0.30, -0.82},    {"calm", 0.05, -0.88},     {"bored", -0.35, -0.80},
    {"depressed", -0.62, -0.60},{"sad", -0.85, -0.30},     {"despairing", -0.86, -0.12},
    {"afraid", -0.78, 0.38},    {"angry", -0.60, 0.64},    {"furious", -0.32, 0.82},
    {"alarmed", -0.05, 0.88},
};

const EfDiscWord *ef_disc_words(int *n)
{
    *n = (int)(sizeof k_words / sizeof k_words[0]);
    return k_words;
}

void ef_disc_from_screen(float cx, float cy, float r, float px, float py, double *e, double *a)
{
    double x = r > 0 ? (px - cx) / r : 0, y = r > 0 ? -(py - cy) / r : 0;
    double d = sqrt(x * x + y * y);
    if (d > 1.0) {
        x /= d;
        y /= d;
    }
    *e = x;
    *a = y;
}

void ef_disc_to_screen(float cx, float cy, float r, double e, double a, float *px, float *py)
{
    *px = cx + (float)(e * r);
    *py = cy - (float)(a * r);
}

void ef_disc_colour(double e, double a, uint8_t *r, uint8_t *g, uint8_t *b)
{
    /* Anchors at 45, 135, 225, 315 degrees: yellow, red, blue, green. */
    static const double anchor[4][3] = {{255, 220, 0}, {230, 40, 40}, {50, 90, 255}, {40, 200, 70}};
    double ang = atan2(a, e) * (180.0 / 3.14159265358979323846);
    if (ang < 0) ang += 360.0;
    double pos = (ang - 45.0) / 90.0;
    if (pos < 0) pos += 4.0;
    int i0 = (int)floor(pos) % 4, i1 = (i0 + 1) % 4;
    double t = pos - floor(pos);
    double rad = sqrt(e * e + a * a);
    if (rad > 1) rad = 1;
    double w = 0.25 + 0.75 * rad; /* toward white at the centre */
    double c[3];
    for (int k = 0; k < 3; k++) {
        double v = anchor[i0][k] * (1 - t) + anchor[i1][k] * t;
        c[k] = 255.0 * (1 - w) + v * w;
    }
    *r = (uint8_t)lround(c[0]);
    *g = (uint8_t)lround(c[1]);
    *b = (uint8_t)lround(c[2]);
}

const char *ef_disc_quadrant(double e, double a)
{
    if (e * e + a * a < 0.01) return "neutral";
    if (a >= 0) return e >= 0 ? "active positive" : "active negative";
    return e >= 0 ? "passive positive" : "passive negative";
}
