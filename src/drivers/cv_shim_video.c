/* The shim's video writer (cv_shim.h): Motion-JPEG in an AVI file, each
 * frame a JPEG from libjpeg, the container written here. It replaced
 * cv::VideoWriter, so that the program needs OpenCV's videoio (and its
 * FFmpeg, GStreamer, ...: ~60 MB resident at start-up) only where a camera
 * is read through it (CAMERA=opencv). OpenCV, FFmpeg and players read the
 * files back.
 *
 * Layout (AVI 1.0, RIFF little-endian): RIFF 'AVI ' { LIST 'hdrl' { avih,
 * LIST 'strl' { strh, strf } }, LIST 'movi' { '00dc' JPEG ... }, idx1 }.
 * The sizes and frame counts in the headers are patched at close, and the
 * index is made then by walking the 'movi' chunks in the file, so a frame
 * costs no memory beyond the JPEG buffer taken at open. */
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h> /* after stdio.h: it uses FILE and size_t */

#include "drivers/cv_shim.h"

struct cvshim_video_writer {
    FILE *f;
    char path[512];
    int width, height, frames, failed;
    long movi_at;          /* file offset of the 'movi' fourcc */
    long max_chunk;        /* bytes of the largest frame */
    unsigned char *jpeg;   /* JPEG buffer, grown by libjpeg only if a frame needs more */
    unsigned long jpeg_cap;
    struct jpeg_compress_struct c;
    struct jpeg_error_mgr jerr;
    jmp_buf jump;
};

enum { AVIF_HASINDEX = 0x10, AVIIF_KEYFRAME = 0x10, JPEG_QUALITY = 90 };
/* Offsets of the fields patched at close. */
enum { AT_RIFF_SIZE = 4, AT_AVIH_FRAMES = 48, AT_AVIH_BUFSIZE = 60, AT_STRH_LENGTH = 140, AT_STRH_BUFSIZE = 144 };

static void put32(unsigned char *p, unsigned long v)
{
    p[0] = (unsigned char)v, p[1] = (unsigned char)(v >> 8), p[2] = (unsigned char)(v >> 16),
    p[3] = (unsigned char)(v >> 24);
}
static void put16(unsigned char *p, unsigned v) { p[0] = (unsigned char)v, p[1] = (unsigned char)(v >> 8); }
static void put4cc(unsigned char *p, const char *cc) { memcpy(p, cc, 4); }

static int write_at(FILE *f, long at, unsigned long v)
{
    unsigned char b[4];
    put32(b, v);
    return fseek(f, at, SEEK_SET) == 0 && fwrite(b, 1, 4, f) == 4;
}

static void on_jpeg_error(j_common_ptr c)
{
    cvshim_video_writer *w = (cvshim_video_writer *)c->client_data;
    longjmp(w->jump, 1);
}

mv_status cvshim_video_writer_open(const char *path, int width, int height, double fps,
                                   cvshim_video_writer **out)
{
    if (!path || !out || width <= 0 || height <= 0 || width > 65535 || height > 65535 || !(fps > 0) || fps > 1e6)
        return MV_FAIL(MV_ERR_ARG, "need a path, a positive size and frame rate");
    *out = NULL;
    cvshim_video_writer *w = calloc(1, sizeof *w);
    if (!w)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for a video writer");
    snprintf(w->path, sizeof w->path, "%s", path);
    w->width = width;
    w->height = height;
    w->jpeg_cap = (unsigned long)width * (unsigned long)height * 3 + 65536;
    w->jpeg = malloc(w->jpeg_cap);
    w->f = fopen(path, "w+b");
    if (!w->jpeg || !w->f) {
        if (w->f)
            fclose(w->f);
        free(w->jpeg);
        free(w);
        return MV_FAIL(MV_ERR_IO, "%s: cannot open a video writer", path);
    }
    w->c.err = jpeg_std_error(&w->jerr);
    w->jerr.error_exit = on_jpeg_error;
    w->c.client_data = w;
    jpeg_create_compress(&w->c);

    /* The headers, with the frame counts and sizes zero until close. */
    unsigned char h[224] = {0};
    const unsigned long rate = (unsigned long)(fps * 1000.0 + 0.5), us = (unsigned long)(1e6 / fps + 0.5);
    put4cc(h, "RIFF"), put4cc(h + 8, "AVI ");
    put4cc(h + 12, "LIST"), put32(h + 16, 192), put4cc(h + 20, "hdrl");
    put4cc(h + 24, "avih"), put32(h + 28, 56);
    put32(h + 32, us);                /* microseconds per frame */
    put32(h + 44, AVIF_HASINDEX);     /* flags */
    put32(h + 56, 1);                 /* streams */
    put32(h + 64, (unsigned long)width), put32(h + 68, (unsigned long)height);
    put4cc(h + 88, "LIST"), put32(h + 92, 116), put4cc(h + 96, "strl");
    put4cc(h + 100, "strh"), put32(h + 104, 56);
    put4cc(h + 108, "vids"), put4cc(h + 112, "MJPG");
    put32(h + 128, 1000), put32(h + 132, rate); /* scale, rate: frames per second = rate / scale */
    put32(h + 148, 0xFFFFFFFFul);               /* quality: default */
    put16(h + 160, (unsigned)width), put16(h + 162, (unsigned)height); /* rcFrame right, bottom */
    put4cc(h + 164, "strf"), put32(h + 168, 40);
    put32(h + 172, 40), put32(h + 176, (unsigned long)width), put32(h + 180, (unsigned long)height);
    put16(h + 184, 1), put16(h + 186, 24), put4cc(h + 188, "MJPG");
    put32(h + 192, (unsigned long)width * (unsigned long)height * 3);
    put4cc(h + 212, "LIST"), put4cc(h + 220, "movi");
    w->movi_at = 220;
    if (fwrite(h, 1, sizeof h, w->f) != sizeof h) {
        cvshim_video_writer_close(w);
        remove(path);
        return MV_FAIL(MV_ERR_IO, "%s: cannot write the video's header", path);
    }
    *out = w;
    return MV_OK;
}

mv_status cvshim_video_writer_add_rgb(cvshim_video_writer *w, const uint8_t *rgb)
{
    if (!w || !rgb)
        return MV_FAIL(MV_ERR_ARG, "need a writer and pixels");
    if (w->failed)
        return MV_ERR_IO;
    unsigned char *buf = w->jpeg;
    unsigned long size = w->jpeg_cap;
    if (setjmp(w->jump)) {
        char msg[JMSG_LENGTH_MAX];
        (*w->c.err->format_message)((j_common_ptr)&w->c, msg);
        jpeg_abort_compress(&w->c);
        w->failed = 1;
        return MV_FAIL(MV_ERR_IO, "%s: frame %d: %s", w->path, w->frames, msg);
    }
    jpeg_mem_dest(&w->c, &buf, &size);
    w->c.image_width = (JDIMENSION)w->width;
    w->c.image_height = (JDIMENSION)w->height;
    w->c.input_components = 3;
    w->c.in_color_space = JCS_RGB;
    jpeg_set_defaults(&w->c);
    jpeg_set_quality(&w->c, JPEG_QUALITY, TRUE);
    jpeg_start_compress(&w->c, TRUE);
    while (w->c.next_scanline < w->c.image_height) {
        JSAMPROW row = (JSAMPROW)(rgb + (size_t)w->c.next_scanline * (size_t)w->width * 3);
        jpeg_write_scanlines(&w->c, &row, 1);
    }
    jpeg_finish_compress(&w->c);
    if (buf != w->jpeg) { /* libjpeg grew it: keep the larger one */
        free(w->jpeg);
        w->jpeg = buf;
        w->jpeg_cap = size;
    }
    unsigned char ck[8];
    put4cc(ck, "00dc"), put32(ck + 4, size);
    const unsigned char pad = 0;
    if (fwrite(ck, 1, 8, w->f) != 8 || fwrite(buf, 1, size, w->f) != size ||
        ((size & 1) && fwrite(&pad, 1, 1, w->f) != 1)) {
        w->failed = 1;
        return MV_FAIL(MV_ERR_IO, "%s: cannot write frame %d (disk full?)", w->path, w->frames);
    }
    if ((long)size > w->max_chunk)
        w->max_chunk = (long)size;
    w->frames++;
    return MV_OK;
}

/* Appends idx1 from the chunks after 'movi', then patches the headers. */
static int finish(cvshim_video_writer *w)
{
    if (fflush(w->f) != 0)
        return 0;
    const long end = ftell(w->f);
    unsigned char e[16];
    long at = w->movi_at + 4;
    if (!write_at(w->f, w->movi_at - 4, (unsigned long)(end - w->movi_at)))
        return 0;
    /* idx1 follows the frames: each entry is read from the chunk headers. */
    if (fseek(w->f, end, SEEK_SET) != 0)
        return 0;
    put4cc(e, "idx1"), put32(e + 4, (unsigned long)w->frames * 16);
    if (fwrite(e, 1, 8, w->f) != 8)
        return 0;
    long idx_at = end + 8;
    for (int i = 0; i < w->frames; i++) {
        unsigned char ck[8];
        if (fseek(w->f, at, SEEK_SET) != 0 || fread(ck, 1, 8, w->f) != 8)
            return 0;
        const unsigned long size = (unsigned long)ck[4] | (unsigned long)ck[5] << 8 | (unsigned long)ck[6] << 16 |
                                   (unsigned long)ck[7] << 24;
        put4cc(e, "00dc"), put32(e + 4, AVIIF_KEYFRAME), put32(e + 8, (unsigned long)(at - w->movi_at)),
            put32(e + 12, size);
        if (fseek(w->f, idx_at, SEEK_SET) != 0 || fwrite(e, 1, 16, w->f) != 16)
            return 0;
        idx_at += 16;
        at += 8 + (long)((size + 1) & ~1ul);
    }
    return write_at(w->f, AT_RIFF_SIZE, (unsigned long)(idx_at - 8)) &&
           write_at(w->f, AT_AVIH_FRAMES, (unsigned long)w->frames) &&
           write_at(w->f, AT_AVIH_BUFSIZE, (unsigned long)w->max_chunk) &&
           write_at(w->f, AT_STRH_LENGTH, (unsigned long)w->frames) &&
           write_at(w->f, AT_STRH_BUFSIZE, (unsigned long)w->max_chunk);
}

void cvshim_video_writer_close(cvshim_video_writer *w)
{
    if (!w)
        return;
    int ok = !w->failed && finish(w);
    ok &= fclose(w->f) == 0;
    if (!ok)
        mv_log(MV_LOG_ERROR, __func__, "%s: cannot finish the video (disk full?)", w->path);
    jpeg_destroy_compress(&w->c);
    free(w->jpeg);
    free(w);
}
