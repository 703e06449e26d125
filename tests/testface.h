/* The synthetic upright 68-point face of the fapgen and reliability tests (header-only):
 * subject's right eye on the image left, inter-ocular distance 70, centred on the origin. */
#ifndef EF_TESTS_TESTFACE_H
#define EF_TESTS_TESTFACE_H

#include <math.h>

#include "core/shape.h"

static inline void ef_test_make_face(EfShape *s)
{
    for (int k = 0; k < 17; k++) {
        double th = M_PI - k * M_PI / 16.0;
        s->x[k] = 75.0 * cos(th);
        s->y[k] = 90.0 * sin(th);
    }
    static const double brow[5][2] = {{-60, -38}, {-50, -45}, {-38, -48}, {-26, -46}, {-15, -41}};
    for (int k = 0; k < 5; k++) {
        s->x[17 + k] = brow[k][0];
        s->y[17 + k] = brow[k][1];
        s->x[26 - k] = -brow[k][0];
        s->y[26 - k] = brow[k][1];
    }
    for (int k = 0; k < 4; k++) {
        s->x[27 + k] = 0;
        s->y[27 + k] = -25 + 10 * k;
    }
    static const double base[5][2] = {{-15, 18}, {-8, 21}, {0, 22}, {8, 21}, {15, 18}};
    for (int k = 0; k < 5; k++) {
        s->x[31 + k] = base[k][0];
        s->y[31 + k] = base[k][1];
    }
    static const double reye[6][2] = {{-50, -20}, {-40, -26}, {-30, -26}, {-20, -20}, {-30, -14}, {-40, -14}};
    static const double leye[6][2] = {{20, -20}, {30, -26}, {40, -26}, {50, -20}, {40, -14}, {30, -14}};
    for (int k = 0; k < 6; k++) {
        s->x[36 + k] = reye[k][0];
        s->y[36 + k] = reye[k][1];
        s->x[42 + k] = leye[k][0];
        s->y[42 + k] = leye[k][1];
    }
    static const double mo[12][2] = {{-25, 45}, {-15, 40}, {-5, 38}, {0, 39},  {5, 38},  {15, 40},
                                     {25, 45},  {15, 52},  {5, 55},  {0, 55}, {-5, 55}, {-15, 52}};
    for (int k = 0; k < 12; k++) {
        s->x[48 + k] = mo[k][0];
        s->y[48 + k] = mo[k][1];
    }
    static const double mi[8][2] = {{-20, 45}, {-8, 44}, {0, 44}, {8, 44}, {20, 45}, {8, 47}, {0, 47}, {-8, 47}};
    for (int k = 0; k < 8; k++) {
        s->x[60 + k] = mi[k][0];
        s->y[60 + k] = mi[k][1];
    }
}

#endif
