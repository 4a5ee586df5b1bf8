// The OpenCV shim: PNG and video I/O and drawing for the C program.
// OpenCV may throw from imwrite/imread/VideoWriter; we build with
// -fno-exceptions, so every call checks results instead and reports through
// MV_FAIL. The Mats here wrap caller memory; nothing is kept between calls.
#include "drivers/cv_shim.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <sys/stat.h>

#include <vector>

extern "C" {
#include "common/mv_outfile.h"
}

namespace {

// A PNG whole or absent: encoded in memory, then written to a temporary file
// renamed over `path` (common/mv_outfile.h), so that a full disk or a
// file-size limit leaves no half-written picture.
mv_status write_png(const char *path, const cv::Mat &m, const char *func)
{
    std::vector<uchar> png;
    if (!cv::imencode(".png", m, png)) {
        mv_log(MV_LOG_ERROR, func, "%s: cannot encode PNG", path);
        return MV_ERR_IO;
    }
    mv_outfile of;
    char err[700];
    if (mv_outfile_open(&of, path, err, sizeof err) != MV_OK) {
        mv_log(MV_LOG_ERROR, func, "%s", err);
        return MV_ERR_IO;
    }
    fwrite(png.data(), 1, png.size(), of.f);
    if (mv_outfile_commit(&of, err, sizeof err) != MV_OK) {
        mv_log(MV_LOG_ERROR, func, "%s", err);
        return MV_ERR_IO;
    }
    return MV_OK;
}

bool file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

// Loads a PNG as stored (any depth, any channel count), or logs why not.
mv_status load(const char *path, cv::Mat &out, const char *func)
{
    if (!file_exists(path)) {
        mv_log(MV_LOG_ERROR, func, "%s: no such file", path);
        return MV_ERR_IO;
    }
    out = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (out.empty()) {
        mv_log(MV_LOG_ERROR, func, "%s: not a readable image", path);
        return MV_ERR_IO;
    }
    return MV_OK;
}

mv_status check_size(const cv::Mat &m, int width, int height, const char *path, const char *func)
{
    if (m.cols != width || m.rows != height) {
        mv_log(MV_LOG_ERROR, func, "%s: image is %dx%d, expected %dx%d", path, m.cols, m.rows, width, height);
        return MV_ERR_ARG;
    }
    return MV_OK;
}

// Loads `path`, which must be an 8-bit image of exactly width x height.
mv_status load_8bit(const char *path, int width, int height, cv::Mat &out, const char *func)
{
    mv_status s = load(path, out, func);
    if (s == MV_OK)
        s = check_size(out, width, height, path, func);
    if (s == MV_OK && out.depth() != CV_8U) {
        mv_log(MV_LOG_ERROR, func, "%s: expected an 8-bit image", path);
        s = MV_ERR_ARG;
    }
    return s;
}

} // namespace

struct cvshim_video_writer {
    cv::VideoWriter writer;
    cv::Mat bgr;
    int width, height;
};

extern "C" {

mv_status cvshim_write_png8(const char *path, const uint8_t *pix, int width, int height, int channels)
{
    if (!path || !pix || width <= 0 || height <= 0 || (channels != 1 && channels != 3))
        return MV_FAIL(MV_ERR_ARG, "need a path, pixels, a positive size and 1 or 3 channels");
    cv::Mat m(height, width, channels == 1 ? CV_8UC1 : CV_8UC3, const_cast<uint8_t *>(pix));
    cv::Mat out = m;
    if (channels == 3)
        cv::cvtColor(m, out, cv::COLOR_RGB2BGR);
    return write_png(path, out, __func__);
}

mv_status cvshim_write_png16(const char *path, const uint16_t *pix, int width, int height)
{
    if (!path || !pix || width <= 0 || height <= 0)
        return MV_FAIL(MV_ERR_ARG, "need a path, pixels and a positive size");
    cv::Mat m(height, width, CV_16UC1, const_cast<uint16_t *>(pix));
    return write_png(path, m, __func__);
}

mv_status cvshim_png_size(const char *path, int *width, int *height, int *channels, int *bits)
{
    cv::Mat m;
    mv_status s = load(path, m, __func__);
    if (s != MV_OK)
        return s;
    if (width) *width = m.cols;
    if (height) *height = m.rows;
    if (channels) *channels = m.channels();
    if (bits) *bits = m.depth() == CV_16U ? 16 : 8;
    return MV_OK;
}

mv_status cvshim_read_png_grey(const char *path, uint8_t *grey, int width, int height)
{
    cv::Mat m;
    mv_status s = load_8bit(path, width, height, m, __func__);
    if (s != MV_OK)
        return s;
    cv::Mat dst(height, width, CV_8UC1, grey);
    if (m.channels() == 1)
        m.copyTo(dst);
    else if (m.channels() == 3)
        cv::cvtColor(m, dst, cv::COLOR_BGR2GRAY);
    else
        cv::cvtColor(m, dst, cv::COLOR_BGRA2GRAY);
    return MV_OK;
}

mv_status cvshim_read_png_rgb(const char *path, uint8_t *rgb, int width, int height)
{
    cv::Mat m;
    mv_status s = load_8bit(path, width, height, m, __func__);
    if (s != MV_OK)
        return s;
    cv::Mat dst(height, width, CV_8UC3, rgb);
    if (m.channels() == 1)
        cv::cvtColor(m, dst, cv::COLOR_GRAY2RGB);
    else if (m.channels() == 3)
        cv::cvtColor(m, dst, cv::COLOR_BGR2RGB);
    else
        cv::cvtColor(m, dst, cv::COLOR_BGRA2RGB);
    return MV_OK;
}

mv_status cvshim_read_png16(const char *path, uint16_t *pix, int width, int height)
{
    cv::Mat m;
    mv_status s = load(path, m, __func__);
    if (s == MV_OK)
        s = check_size(m, width, height, path, __func__);
    if (s != MV_OK)
        return s;
    if (m.depth() != CV_16U || m.channels() != 1)
        return MV_FAIL(MV_ERR_ARG, "%s: expected a 16-bit single-channel image", path);
    m.copyTo(cv::Mat(height, width, CV_16UC1, pix));
    return MV_OK;
}

void cvshim_draw_circle(uint8_t *rgb, int width, int height, double u, double v, int radius_px,
                        const uint8_t color[3], int filled)
{
    cv::Mat m(height, width, CV_8UC3, rgb);
    // Drawn in RGB memory, so the Scalar is given in memory order.
    cv::circle(m, cv::Point2d(u, v), radius_px, cv::Scalar(color[0], color[1], color[2]),
               filled ? cv::FILLED : 1, cv::LINE_AA);
}

void cvshim_draw_line(uint8_t *rgb, int width, int height, double u0, double v0, double u1, double v1,
                      const uint8_t color[3], int thickness_px)
{
    cv::Mat m(height, width, CV_8UC3, rgb);
    cv::line(m, cv::Point2d(u0, v0), cv::Point2d(u1, v1), cv::Scalar(color[0], color[1], color[2]),
             thickness_px, cv::LINE_AA);
}

void cvshim_draw_text(uint8_t *rgb, int width, int height, int u, int v, const char *text,
                      const uint8_t color[3], double scale)
{
    cv::Mat m(height, width, CV_8UC3, rgb);
    cv::putText(m, text, cv::Point(u, v), cv::FONT_HERSHEY_SIMPLEX, scale,
                cv::Scalar(color[0], color[1], color[2]), 1, cv::LINE_AA);
}

mv_status cvshim_video_writer_open(const char *path, int width, int height, double fps,
                                   cvshim_video_writer **out)
{
    if (!path || !out || width <= 0 || height <= 0 || !(fps > 0))
        return MV_FAIL(MV_ERR_ARG, "need a path, a positive size and frame rate");
    cvshim_video_writer *w = new cvshim_video_writer;
    w->width = width;
    w->height = height;
    // MJPG in AVI: readable by every OpenCV build and by V4L2-era tools.
    w->writer.open(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, cv::Size(width, height), true);
    if (!w->writer.isOpened()) {
        delete w;
        return MV_FAIL(MV_ERR_IO, "%s: cannot open a video writer", path);
    }
    w->bgr.create(height, width, CV_8UC3);
    *out = w;
    return MV_OK;
}

mv_status cvshim_video_writer_add_rgb(cvshim_video_writer *w, const uint8_t *rgb)
{
    if (!w || !rgb)
        return MV_FAIL(MV_ERR_ARG, "need a writer and pixels");
    cv::Mat m(w->height, w->width, CV_8UC3, const_cast<uint8_t *>(rgb));
    cv::cvtColor(m, w->bgr, cv::COLOR_RGB2BGR);
    w->writer.write(w->bgr);
    return MV_OK;
}

void cvshim_video_writer_close(cvshim_video_writer *w)
{
    if (!w)
        return;
    w->writer.release();
    delete w;
}

} // extern "C"
