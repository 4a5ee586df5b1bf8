// The OpenCV shim: PNG I/O (libpng, cv_shim_png.c) with OpenCV's colour
// conversions, and drawing, for the C program; the video writer is
// cv_shim_video.c. OpenCV may throw; we build with -fno-exceptions, so every
// call checks results instead and reports through MV_FAIL. The Mats here wrap
// caller memory; nothing is kept between calls.
#include "drivers/cv_shim.h"

#include <cstring>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "drivers/cv_shim_png.h"

namespace {

// Loads a PNG as stored (any depth, any channel count), or logs why not.
mv_status load(const char *path, cvshim_png &out, const char *func)
{
    (void)func; /* cvshim_png_load has said why not */
    return cvshim_png_load(path, 0, &out);
}

mv_status check_size(const cvshim_png &m, int width, int height, const char *path, const char *func)
{
    if (m.width != width || m.height != height) {
        mv_log(MV_LOG_ERROR, func, "%s: image is %dx%d, expected %dx%d", path, m.width, m.height, width, height);
        return MV_ERR_ARG;
    }
    return MV_OK;
}

// Loads `path`, which must be an 8-bit image of exactly width x height.
mv_status load_8bit(const char *path, int width, int height, cvshim_png &out, const char *func)
{
    mv_status s = load(path, out, func);
    if (s == MV_OK)
        s = check_size(out, width, height, path, func);
    if (s == MV_OK && out.bits != 8) {
        mv_log(MV_LOG_ERROR, func, "%s: expected an 8-bit image", path);
        s = MV_ERR_ARG;
    }
    if (s != MV_OK)
        cvshim_png_free(&out);
    return s;
}

// A Mat header over the decoded pixels (R, G, B(, A) order in memory).
cv::Mat view(const cvshim_png &m)
{
    return cv::Mat(m.height, m.width, CV_MAKETYPE(m.bits == 16 ? CV_16U : CV_8U, m.channels), m.pix);
}

} // namespace

extern "C" {

mv_status cvshim_write_png8(const char *path, const uint8_t *pix, int width, int height, int channels)
{
    if (!path || !pix || width <= 0 || height <= 0 || (channels != 1 && channels != 3))
        return MV_FAIL(MV_ERR_ARG, "need a path, pixels, a positive size and 1 or 3 channels");
    return cvshim_png_save(path, pix, width, height, channels, 8);
}

mv_status cvshim_write_png16(const char *path, const uint16_t *pix, int width, int height)
{
    if (!path || !pix || width <= 0 || height <= 0)
        return MV_FAIL(MV_ERR_ARG, "need a path, pixels and a positive size");
    return cvshim_png_save(path, pix, width, height, 1, 16);
}

mv_status cvshim_png_size(const char *path, int *width, int *height, int *channels, int *bits)
{
    cvshim_png m;
    mv_status s = cvshim_png_load(path, 1, &m);
    if (s != MV_OK)
        return s;
    if (width) *width = m.width;
    if (height) *height = m.height;
    if (channels) *channels = m.channels;
    if (bits) *bits = m.bits;
    return MV_OK;
}

mv_status cvshim_read_png_grey(const char *path, uint8_t *grey, int width, int height)
{
    cvshim_png m;
    mv_status s = load_8bit(path, width, height, m, __func__);
    if (s != MV_OK)
        return s;
    cv::Mat src = view(m), dst(height, width, CV_8UC1, grey);
    if (m.channels == 1)
        src.copyTo(dst);
    else if (m.channels == 3)
        cv::cvtColor(src, dst, cv::COLOR_RGB2GRAY);
    else
        cv::cvtColor(src, dst, cv::COLOR_RGBA2GRAY);
    cvshim_png_free(&m);
    return MV_OK;
}

mv_status cvshim_read_png_rgb(const char *path, uint8_t *rgb, int width, int height)
{
    cvshim_png m;
    mv_status s = load_8bit(path, width, height, m, __func__);
    if (s != MV_OK)
        return s;
    cv::Mat src = view(m), dst(height, width, CV_8UC3, rgb);
    if (m.channels == 1)
        cv::cvtColor(src, dst, cv::COLOR_GRAY2RGB);
    else if (m.channels == 3)
        src.copyTo(dst);
    else
        cv::cvtColor(src, dst, cv::COLOR_RGBA2RGB);
    cvshim_png_free(&m);
    return MV_OK;
}

mv_status cvshim_read_png16(const char *path, uint16_t *pix, int width, int height)
{
    cvshim_png m;
    mv_status s = load(path, m, __func__);
    if (s == MV_OK)
        s = check_size(m, width, height, path, __func__);
    if (s == MV_OK && (m.bits != 16 || m.channels != 1))
        s = MV_FAIL(MV_ERR_ARG, "%s: expected a 16-bit single-channel image", path);
    if (s == MV_OK)
        memcpy(pix, m.pix, (size_t)width * (size_t)height * sizeof *pix);
    cvshim_png_free(&m);
    return s;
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

} // extern "C"
