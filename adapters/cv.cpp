// OpenCV behind emofap's C interface (adapters/cv.h).
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <exception>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <opencv2/videoio.hpp>
#include <sys/stat.h>

extern "C" {
#include "adapters/cv.h"
#include "core/alloc.h"
#include "core/error.h"
}

#define EF_CV_TRY try {
#define EF_CV_CATCH(where_)                                                                      \
    }                                                                                          \
    catch (const std::exception &ex) { return ef_error_set(EF_ERR_INTERNAL, "%s: OpenCV: %s", where_, ex.what()); } \
    catch (...) { return ef_error_set(EF_ERR_INTERNAL, "%s: OpenCV: unknown exception", where_); }

// ---- video decoding ----
struct EfCvVideo {
    cv::VideoCapture cap;
    int width = 0, height = 0;
    double fps = 0;
    int count = 0;
    cv::Mat frame, rgb;
};

extern "C" EfCvVideo *ef_cv_video_open(const char *path)
{
    try {
        struct stat st;
        if (stat(path, &st) != 0) {
            ef_error_set(EF_ERR_NOTFOUND, "%s: no such video file", path);
            return nullptr;
        }
        EfCvVideo *v = new EfCvVideo();
        if (!v->cap.open(path) || !v->cap.isOpened()) {
            delete v;
            ef_error_set(EF_ERR_FORMAT, "%s: not a video OpenCV can decode", path);
            return nullptr;
        }
        v->width = (int)v->cap.get(cv::CAP_PROP_FRAME_WIDTH);
        v->height = (int)v->cap.get(cv::CAP_PROP_FRAME_HEIGHT);
        v->fps = v->cap.get(cv::CAP_PROP_FPS);
        v->count = (int)v->cap.get(cv::CAP_PROP_FRAME_COUNT);
        if (v->width <= 0 || v->height <= 0 || v->width > 16384 || v->height > 16384) {
            delete v;
            ef_error_set(EF_ERR_FORMAT, "%s: unsupported video frame size", path);
            return nullptr;
        }
        if (!(v->fps > 0 && v->fps < 1000)) v->fps = 25.0;
        return v;
    } catch (const std::exception &ex) {
        ef_error_set(EF_ERR_FORMAT, "%s: OpenCV: %s", path, ex.what());
        return nullptr;
    } catch (...) {
        ef_error_set(EF_ERR_FORMAT, "%s: OpenCV: unknown exception", path);
        return nullptr;
    }
}

extern "C" void ef_cv_video_close(EfCvVideo *v)
{
    try {
        delete v;
    } catch (...) {
    }
}

extern "C" int ef_cv_video_width(const EfCvVideo *v) { return v->width; }
extern "C" int ef_cv_video_height(const EfCvVideo *v) { return v->height; }
extern "C" double ef_cv_video_fps(const EfCvVideo *v) { return v->fps; }
extern "C" int ef_cv_video_frame_count_hint(const EfCvVideo *v) { return v->count; }

extern "C" int ef_cv_video_read_rgb(EfCvVideo *v, uint8_t *rgb)
{
    EF_CV_TRY
    if (!v->cap.read(v->frame) || v->frame.empty()) return 0;
    if (v->frame.cols != v->width || v->frame.rows != v->height)
        return ef_error_set(EF_ERR_FORMAT, "video frame size changed mid-stream (%dx%d)", v->frame.cols, v->frame.rows);
    cv::Mat out(v->height, v->width, CV_8UC3, rgb);
    if (v->frame.channels() == 3) cv::cvtColor(v->frame, out, cv::COLOR_BGR2RGB);
    else if (v->frame.channels() == 1) cv::cvtColor(v->frame, out, cv::COLOR_GRAY2RGB);
    else cv::cvtColor(v->frame, out, cv::COLOR_BGRA2RGB);
    return 1;
    EF_CV_CATCH("video decode")
}

// ---- face detection ----
struct EfCvCascade {
    cv::CascadeClassifier clf;
};

extern "C" EfCvCascade *ef_cv_cascade_load(const char *path)
{
    try {
        struct stat st;
        if (stat(path, &st) != 0) {
            ef_error_set(EF_ERR_NOTFOUND, "%s: no such cascade file (install opencv-data)", path);
            return nullptr;
        }
        EfCvCascade *c = new EfCvCascade();
        if (!c->clf.load(path)) {
            delete c;
            ef_error_set(EF_ERR_FORMAT, "%s: not an OpenCV cascade", path);
            return nullptr;
        }
        return c;
    } catch (const std::exception &ex) {
        ef_error_set(EF_ERR_FORMAT, "%s: OpenCV: %s", path, ex.what());
        return nullptr;
    } catch (...) {
        ef_error_set(EF_ERR_FORMAT, "%s: OpenCV: unknown exception", path);
        return nullptr;
    }
}

extern "C" void ef_cv_cascade_free(EfCvCascade *c)
{
    try {
        delete c;
    } catch (...) {
    }
}

extern "C" int ef_cv_cascade_detect(EfCvCascade *c, const uint8_t *gray, int width, int height, int min_size,
                                    EfRect *rects, int max, int *n)
{
    EF_CV_TRY
    *n = 0;
    cv::Mat img(height, width, CV_8UC1, const_cast<uint8_t *>(gray));
    cv::Mat eq;
    cv::equalizeHist(img, eq);
    std::vector<cv::Rect> faces;
    int ms = min_size > 0 ? min_size : std::max(24, std::min(width, height) / 8);
    c->clf.detectMultiScale(eq, faces, 1.1, 4, 0, cv::Size(ms, ms));
    std::sort(faces.begin(), faces.end(), [](const cv::Rect &a, const cv::Rect &b) { return a.area() > b.area(); });
    int k = std::min<int>(max, (int)faces.size());
    for (int i = 0; i < k; i++) {
        rects[i].x = faces[i].x;
        rects[i].y = faces[i].y;
        rects[i].w = faces[i].width;
        rects[i].h = faces[i].height;
    }
    *n = k;
    return 0;
    EF_CV_CATCH("face detection")
}

// ---- tracker ----
extern "C" int ef_cv_pyr_down(const uint8_t *src, int w, int h, uint8_t *dst)
{
    EF_CV_TRY
    if (w < 2 || h < 2) return ef_error_set(EF_ERR_RANGE, "pyramid: image %dx%d too small", w, h);
    cv::Mat in(h, w, CV_8UC1, const_cast<uint8_t *>(src));
    cv::Mat out((h + 1) / 2, (w + 1) / 2, CV_8UC1, dst);
    cv::pyrDown(in, out, out.size());
    return 0;
    EF_CV_CATCH("pyrDown")
}
