// dlib behind emofap's C interface (adapters/dlib.h).
#include <algorithm>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>

extern "C" {
#include "adapters/dlib.h"
#include "core/error.h"
}

struct EfDlib {
    dlib::frontal_face_detector det;
    dlib::shape_predictor sp;
};

extern "C" EfDlib *ef_dlib_new(const char *predictor_path)
{
    const char *p = predictor_path ? predictor_path : EF_DLIB_DEFAULT_MODEL;
    EfDlib *d = nullptr;
    try {
        d = new EfDlib();
        d->det = dlib::get_frontal_face_detector();
        dlib::deserialize(p) >> d->sp;
        if (d->sp.num_parts() != 68) {
            ef_error_set(EF_ERR_FORMAT, "%s: dlib predictor has %lu parts, expected 68", p, (unsigned long)d->sp.num_parts());
            delete d;
            return nullptr;
        }
        return d;
    } catch (const std::exception &ex) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: dlib: %s", p, ex.what());
    } catch (...) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: dlib: unknown exception", p);
    }
    delete d;
    return nullptr;
}

// A plain delete: a destructor cannot throw through it (C++11 destructors are noexcept).
extern "C" void ef_dlib_free(EfDlib *d) { delete d; }

static void wrap(const uint8_t *gray, int w, int h, dlib::array2d<unsigned char> &img)
{
    img.set_size(h, w);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) img[y][x] = gray[(size_t)y * w + x];
}

static void to_shape(const dlib::full_object_detection &fo, EfShape *s)
{
    for (int i = 0; i < EF_SHAPE_N; i++) {
        s->x[i] = (double)fo.part(i).x();
        s->y[i] = (double)fo.part(i).y();
    }
}

extern "C" int ef_dlib_detect(EfDlib *d, const uint8_t *gray, int width, int height, EfShape *shape, double box[4])
{
    try {
        dlib::array2d<unsigned char> img;
        wrap(gray, width, height, img);
        std::vector<dlib::rectangle> faces = d->det(img);
        if (faces.empty()) return ef_error_set(EF_ERR_NOFACE, "no face found (dlib)");
        auto it = std::max_element(faces.begin(), faces.end(),
                                   [](const dlib::rectangle &a, const dlib::rectangle &b) { return a.area() < b.area(); });
        to_shape(d->sp(img, *it), shape);
        if (box) {
            box[0] = (double)it->left();
            box[1] = (double)it->top();
            box[2] = (double)it->width();
            box[3] = (double)it->height();
        }
        return 0;
    } catch (const std::exception &ex) {
        return ef_error_set(EF_ERR_INTERNAL, "dlib: %s", ex.what());
    } catch (...) {
        return ef_error_set(EF_ERR_INTERNAL, "dlib: unknown exception");
    }
}

extern "C" int ef_dlib_predict(EfDlib *d, const uint8_t *gray, int width, int height, const double box[4], EfShape *shape)
{
    try {
        dlib::array2d<unsigned char> img;
        wrap(gray, width, height, img);
        dlib::rectangle r((long)box[0], (long)box[1], (long)(box[0] + box[2] - 1), (long)(box[1] + box[3] - 1));
        to_shape(d->sp(img, r), shape);
        return 0;
    } catch (const std::exception &ex) {
        return ef_error_set(EF_ERR_INTERNAL, "dlib: %s", ex.what());
    } catch (...) {
        return ef_error_set(EF_ERR_INTERNAL, "dlib: unknown exception");
    }
}

struct EfDlibHog {
    dlib::frontal_face_detector det;
};

// dlib's frontal face detector serialized plainly at build time (adapters/dlib_fhog_gen.cpp):
// get_frontal_face_detector() entropy-decodes its compressed copy, ~30x slower.
extern "C" const unsigned char ef_dlib_fhog_model[];
extern "C" const size_t ef_dlib_fhog_model_size;

extern "C" EfDlibHog *ef_dlib_hog_new(void)
{
    EfDlibHog *d = nullptr;
    try {
        d = new EfDlibHog();
        std::istringstream in(std::string(reinterpret_cast<const char *>(ef_dlib_fhog_model), ef_dlib_fhog_model_size));
        dlib::deserialize(d->det, in);
        return d;
    } catch (const std::exception &ex) {
        ef_error_set(EF_ERR_INTERNAL, "dlib HOG detector: %s", ex.what());
    } catch (...) {
        ef_error_set(EF_ERR_INTERNAL, "dlib HOG detector: unknown exception");
    }
    delete d;
    return nullptr;
}

extern "C" void ef_dlib_hog_free(EfDlibHog *d) { delete d; }

extern "C" int ef_dlib_hog_detect(EfDlibHog *d, const uint8_t *gray, int width, int height, const double roi[4],
                                  int upsample, double *boxes, double *scores, int max, int *n)
{
    *n = 0;
    try {
        long x0 = 0, y0 = 0, x1 = width, y1 = height;
        if (roi) {
            x0 = std::max(0L, (long)roi[0]);
            y0 = std::max(0L, (long)roi[1]);
            x1 = std::min((long)width, (long)(roi[0] + roi[2]));
            y1 = std::min((long)height, (long)(roi[1] + roi[3]));
        }
        if (x1 - x0 < 8 || y1 - y0 < 8) return 0;
        dlib::array2d<unsigned char> img(y1 - y0, x1 - x0);
        for (long y = y0; y < y1; y++)
            for (long x = x0; x < x1; x++) img[y - y0][x - x0] = gray[(size_t)y * width + x];
        double f = 1;
        if (upsample > 0) {
            dlib::pyramid_up(img);
            f = 0.5;
        }
        std::vector<dlib::rect_detection> dets;
        d->det(img, dets, 0.0);
        std::sort(dets.begin(), dets.end(), [](const dlib::rect_detection &a, const dlib::rect_detection &b) {
            return a.detection_confidence > b.detection_confidence;
        });
        for (size_t k = 0; k < dets.size() && *n < max; k++) {
            const dlib::rectangle &r = dets[k].rect;
            double *b = boxes + 4 * *n;
            b[0] = x0 + r.left() * f;
            b[1] = y0 + r.top() * f;
            b[2] = r.width() * f;
            b[3] = r.height() * f;
            if (scores) scores[*n] = dets[k].detection_confidence;
            (*n)++;
        }
        return 0;
    } catch (const std::exception &ex) {
        return ef_error_set(EF_ERR_INTERNAL, "dlib HOG detector: %s", ex.what());
    } catch (...) {
        return ef_error_set(EF_ERR_INTERNAL, "dlib HOG detector: unknown exception");
    }
}
