// OpenCV behind emofap's C interface (adapters/cv.h).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <opencv2/videoio.hpp>
#include <cerrno>
#include <fcntl.h>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

extern "C" {
#include "adapters/cv.h"
#include "core/alloc.h"
#include "core/caps.h"
#include "core/error.h"
}

#define EF_CV_TRY try {
#define EF_CV_CATCH(where_)                                                                      \
    }                                                                                          \
    catch (const std::exception &ex) { return ef_error_set(EF_ERR_INTERNAL, "%s: OpenCV: %s", where_, ex.what()); } \
    catch (...) { return ef_error_set(EF_ERR_INTERNAL, "%s: OpenCV: unknown exception", where_); }
// The same boundary for a constructor: the error (code_, naming path_) is set and NULL returned.
#define EF_CV_CATCH_NULL(code_, path_)                                                               \
    }                                                                                              \
    catch (const std::exception &ex) { ef_error_set(code_, "%s: OpenCV: %s", path_, ex.what()); return nullptr; } \
    catch (...) { ef_error_set(code_, "%s: OpenCV: unknown exception", path_); return nullptr; }

// A file an open function needs is there: else the error "PATH: no such WHAT" (EF_ERR_NOTFOUND,
// clearer than OpenCV's own failure on a missing file) and false.
static bool need_file(const char *path, const char *what)
{
    struct stat st;
    if (stat(path, &st) == 0) return true;
    ef_error_set(EF_ERR_NOTFOUND, "%s: no such %s", path, what);
    return false;
}

// The open functions build their object in a unique_ptr and release it on success: every
// early return, and an OpenCV exception caught by EF_CV_CATCH_NULL, frees it. The close and
// free functions are a plain delete: a destructor cannot throw through it (C++11 destructors
// are noexcept; one that threw would end the program before any catch).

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
    EF_CV_TRY
        if (!need_file(path, "video file")) return nullptr;
        auto v = std::make_unique<EfCvVideo>();
        if (!v->cap.open(path, cv::CAP_FFMPEG) || !v->cap.isOpened()) {
            ef_error_set(EF_ERR_FORMAT, "%s: not a video OpenCV can decode", path);
            return nullptr;
        }
        v->width = (int)v->cap.get(cv::CAP_PROP_FRAME_WIDTH);
        v->height = (int)v->cap.get(cv::CAP_PROP_FRAME_HEIGHT);
        v->fps = v->cap.get(cv::CAP_PROP_FPS);
        v->count = (int)v->cap.get(cv::CAP_PROP_FRAME_COUNT);
        if (v->width <= 0 || v->height <= 0 || v->width > 16384 || v->height > 16384) {
            ef_error_set(EF_ERR_FORMAT, "%s: unsupported video frame size", path);
            return nullptr;
        }
        if (ef_check_pixels(path, v->width, v->height, 3) != 0) return nullptr; // core/caps.h, before any frame is decoded
        if (!(v->fps > 0 && v->fps < 1000)) v->fps = 25.0;
        return v.release();
    EF_CV_CATCH_NULL(EF_ERR_FORMAT, path)
}

extern "C" void ef_cv_video_close(EfCvVideo *v) { delete v; }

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
    EF_CV_TRY
        // the package hint only for the packaged path: a path the user gave is theirs to fix
        const bool packaged = strncmp(path, "/usr/share/", 11) == 0;
        if (!need_file(path, packaged ? "cascade file (install opencv-data)" : "cascade file")) return nullptr;
        auto c = std::make_unique<EfCvCascade>();
        if (!c->clf.load(path)) {
            ef_error_set(EF_ERR_FORMAT, "%s: not an OpenCV cascade", path);
            return nullptr;
        }
        return c.release();
    EF_CV_CATCH_NULL(EF_ERR_FORMAT, path)
}

extern "C" void ef_cv_cascade_free(EfCvCascade *c) { delete c; }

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

// ---- synth (rendering) ----
extern "C" int ef_cv_delaunay(const double *xy, int n, int width, int height, int *tris, int max_tris, int *n_tris)
{
    EF_CV_TRY
    *n_tris = 0;
    if (n < 3 || width < 1 || height < 1) return ef_error_set(EF_ERR_RANGE, "delaunay: %d points, %dx%d", n, width, height);
    cv::Subdiv2D sub(cv::Rect(-2, -2, width + 5, height + 5));
    std::vector<int> owner; // Subdiv2D vertex id -> first point index
    for (int i = 0; i < n; i++) {
        const double x = xy[2 * i], y = xy[2 * i + 1];
        if (!(x >= 0 && x <= width && y >= 0 && y <= height))
            return ef_error_set(EF_ERR_RANGE, "delaunay: point %d (%.2f, %.2f) outside the %dx%d image", i, x, y, width,
                                height);
        const int id = sub.insert(cv::Point2f((float)x, (float)y));
        if (id >= (int)owner.size()) owner.resize(id + 1, -1);
        if (owner[id] < 0) owner[id] = i;
    }
    std::vector<cv::Vec6f> list;
    sub.getTriangleList(list);
    int count = 0;
    for (const cv::Vec6f &t : list) {
        int idx[3];
        bool ok = true;
        for (int k = 0; k < 3 && ok; k++) {
            int edge = 0, vertex = 0;
            const int loc = sub.locate(cv::Point2f(t[2 * k], t[2 * k + 1]), edge, vertex);
            if (loc != cv::Subdiv2D::PTLOC_VERTEX || vertex < 0 || vertex >= (int)owner.size() || owner[vertex] < 0)
                ok = false;
            else
                idx[k] = owner[vertex];
        }
        if (!ok) continue;
        if (count >= max_tris) return ef_error_set(EF_ERR_RANGE, "delaunay: more than %d triangles", max_tris);
        for (int k = 0; k < 3; k++) tris[3 * count + k] = idx[k];
        count++;
    }
    *n_tris = count;
    return 0;
    EF_CV_CATCH("delaunay")
}

extern "C" int ef_cv_remap(const uint8_t *src, int w, int h, int ch, const float *map_x, const float *map_y, uint8_t *dst)
{
    EF_CV_TRY
    if (w < 1 || h < 1 || (ch != 1 && ch != 3)) return ef_error_set(EF_ERR_RANGE, "remap: bad image %dx%dx%d", w, h, ch);
    const int type = ch == 1 ? CV_8UC1 : CV_8UC3;
    cv::Mat in(h, w, type, const_cast<uint8_t *>(src));
    cv::Mat out(h, w, type, dst);
    cv::Mat mx(h, w, CV_32FC1, const_cast<float *>(map_x)), my(h, w, CV_32FC1, const_cast<float *>(map_y));
    cv::remap(in, out, mx, my, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    return 0;
    EF_CV_CATCH("remap")
}

extern "C" int ef_cv_resize(const uint8_t *src, int sw, int sh, int ch, uint8_t *dst, int dw, int dh)
{
    EF_CV_TRY
    if (sw < 1 || sh < 1 || dw < 1 || dh < 1 || (ch != 1 && ch != 3))
        return ef_error_set(EF_ERR_RANGE, "resize: bad sizes %dx%d -> %dx%d (%d channels)", sw, sh, dw, dh, ch);
    const int type = ch == 1 ? CV_8UC1 : CV_8UC3;
    cv::Mat in(sh, sw, type, const_cast<uint8_t *>(src)), out(dh, dw, type, dst);
    cv::resize(in, out, cv::Size(dw, dh), 0, 0, (dw < sw || dh < sh) ? cv::INTER_AREA : cv::INTER_LINEAR);
    return 0;
    EF_CV_CATCH("resize")
}

extern "C" int ef_cv_resize_fit(const uint8_t *src, int sw, int sh, int ch, uint8_t *dst, int dw, int dh, uint8_t bg)
{
    EF_CV_TRY
    if (sw < 1 || sh < 1 || dw < 1 || dh < 1 || (ch != 1 && ch != 3))
        return ef_error_set(EF_ERR_RANGE, "resize: bad sizes %dx%d -> %dx%d (%d channels)", sw, sh, dw, dh, ch);
    const int type = ch == 1 ? CV_8UC1 : CV_8UC3;
    cv::Mat in(sh, sw, type, const_cast<uint8_t *>(src)), out(dh, dw, type, dst);
    out.setTo(cv::Scalar::all(bg));
    /* the largest w x h of the source's aspect inside dw x dh, centred */
    int w = dw, h = (int)std::lround((double)sh * dw / sw);
    if (h > dh) h = dh, w = (int)std::lround((double)sw * dh / sh);
    w = std::max(1, std::min(w, dw)), h = std::max(1, std::min(h, dh));
    cv::Mat roi = out(cv::Rect((dw - w) / 2, (dh - h) / 2, w, h));
    cv::resize(in, roi, cv::Size(w, h), 0, 0, (w < sw || h < sh) ? cv::INTER_AREA : cv::INTER_LINEAR);
    return 0;
    EF_CV_CATCH("resize")
}

struct EfCvVideoWriter {
    cv::VideoWriter w;
    int width = 0, height = 0;
    cv::Mat bgr;
    std::string path;
    long frames = 0; /* frames handed to the writer */
};

extern "C" EfCvVideoWriter *ef_cv_video_writer_open(const char *path, int w, int h, double fps)
{
    EF_CV_TRY
        if (w < 1 || h < 1 || !(fps > 0)) {
            ef_error_set(EF_ERR_RANGE, "%s: bad video size %dx%d or fps %g", path, w, h, fps);
            return nullptr;
        }
        std::string p(path);
        int fourcc = cv::VideoWriter::fourcc('m', 'p', '4', 'v');
        if (p.size() >= 4 && (p.compare(p.size() - 4, 4, ".avi") == 0 || p.compare(p.size() - 4, 4, ".AVI") == 0))
            fourcc = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
        auto v = std::make_unique<EfCvVideoWriter>();
        v->width = w;
        v->height = h;
        v->path = p;
        if (!v->w.open(p, fourcc, fps, cv::Size(w, h), true) || !v->w.isOpened()) {
            ef_error_set(EF_ERR_IO, "%s: OpenCV cannot write this video (no encoder for the extension?)", path);
            return nullptr;
        }
        return v.release();
    EF_CV_CATCH_NULL(EF_ERR_IO, path)
}

extern "C" int ef_cv_video_writer_write_rgb(EfCvVideoWriter *v, const uint8_t *rgb)
{
    EF_CV_TRY
    cv::Mat in(v->height, v->width, CV_8UC3, const_cast<uint8_t *>(rgb));
    cv::cvtColor(in, v->bgr, cv::COLOR_RGB2BGR);
    if (!v->w.isOpened()) return ef_error_set(EF_ERR_IO, "%s: the video writer is closed", v->path.c_str());
    v->w.write(v->bgr); /* returns nothing: checked at close (size, fsync, frames read back) */
    v->frames++;
    return 0;
    EF_CV_CATCH("video writer")
}

extern "C" int ef_cv_video_writer_close(EfCvVideoWriter *v)
{
    EF_CV_TRY
    if (!v) return 0;
    v->w.release();
    /* VideoWriter reports no write error: the finished file must exist, be non-empty, reach
     * the disk (fsync) and read back with the frames written (a truncated mp4 does not) */
    const std::string path = v->path;
    const long frames = v->frames;
    delete v;
    struct stat sb;
    if (stat(path.c_str(), &sb) != 0 || sb.st_size <= 0)
        return ef_error_set(EF_ERR_IO, "%s: the video writer produced no file (disk full?)", path.c_str());
    int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return ef_error_set(EF_ERR_IO, "%s: cannot reopen the video: %s", path.c_str(), std::strerror(errno));
    const int sync_rc = ::fsync(fd), sync_errno = errno;
    if (::close(fd) != 0 || sync_rc != 0)
        return ef_error_set(EF_ERR_IO, "%s: cannot sync the video to disk: %s", path.c_str(),
                            std::strerror(sync_rc != 0 ? sync_errno : errno));
    if (frames > 0) {
        cv::VideoCapture cap(path);
        if (!cap.isOpened())
            return ef_error_set(EF_ERR_IO, "%s: the written video does not read back (truncated? disk full?)", path.c_str());
        const double n = cap.get(cv::CAP_PROP_FRAME_COUNT);
        if (n > 0 && std::lround(n) < frames)
            return ef_error_set(EF_ERR_IO, "%s: the written video holds %ld of %ld frames (disk full?)", path.c_str(),
                                std::lround(n), frames);
    }
    return 0;
    EF_CV_CATCH("video writer")
}
