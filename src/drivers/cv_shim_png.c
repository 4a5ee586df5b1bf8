/* PNG reading and writing with libpng (cv_shim_png.h). libpng reports errors
 * by longjmp to the setjmp in each function; what must survive that jump is
 * kept in the `io` struct, reached through a pointer. */
#include "drivers/cv_shim_png.h"

#include "common/mv_outfile.h"

#include <png.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

typedef struct {
    FILE *f;
    png_structp png;
    png_infop info;
    png_bytep *rows;
    void *pix;
    char msg[160];
} io_state;

static void on_error(png_structp png, png_const_charp msg)
{
    io_state *io = png_get_error_ptr(png);
    snprintf(io->msg, sizeof io->msg, "%s", msg);
    png_longjmp(png, 1);
}

static void on_warning(png_structp png, png_const_charp msg) { (void)png, (void)msg; }

static int is_file(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static void read_done(io_state *io)
{
    png_destroy_read_struct(&io->png, &io->info, NULL);
    free(io->rows);
    if (io->f)
        fclose(io->f);
}

mv_status cvshim_png_load(const char *path, int header_only, cvshim_png *out)
{
    memset(out, 0, sizeof *out);
    if (!is_file(path)) {
        mv_log(MV_LOG_ERROR, "cvshim_png_load", "%s: no such file", path);
        return MV_ERR_IO;
    }
    io_state state = {0}, *io = &state;
    unsigned char sig[8];
    io->f = fopen(path, "rb");
    if (!io->f || fread(sig, 1, sizeof sig, io->f) != sizeof sig || png_sig_cmp(sig, 0, sizeof sig)) {
        read_done(io);
        mv_log(MV_LOG_ERROR, "cvshim_png_load", "%s: not a readable image", path);
        return MV_ERR_IO;
    }
    io->png = png_create_read_struct(PNG_LIBPNG_VER_STRING, io, on_error, on_warning);
    io->info = io->png ? png_create_info_struct(io->png) : NULL;
    if (!io->info) {
        read_done(io);
        return MV_FAIL(MV_ERR_NOMEM, "%s: no memory for the PNG reader", path);
    }
    if (setjmp(png_jmpbuf(io->png))) {
        free(io->pix);
        read_done(io);
        memset(out, 0, sizeof *out);
        mv_log(MV_LOG_ERROR, "cvshim_png_load", "%s: not a readable image (%s)", path, io->msg);
        return MV_ERR_IO;
    }
    png_init_io(io->png, io->f);
    png_set_sig_bytes(io->png, sizeof sig);
    /* A decoded image of more than 2^28 samples is not one of ours. */
    png_set_user_limits(io->png, 1u << 15, 1u << 15);
    png_read_info(io->png, io->info);
    const int type = png_get_color_type(io->png, io->info), depth = png_get_bit_depth(io->png, io->info);
    /* As cv::imread(IMREAD_UNCHANGED) gives them: palettes as colour, low
     * bit depths as 8, transparency as an alpha channel, grey + alpha as
     * four channels. */
    if (type == PNG_COLOR_TYPE_PALETTE)
        png_set_palette_to_rgb(io->png);
    if (type == PNG_COLOR_TYPE_GRAY && depth < 8)
        png_set_expand_gray_1_2_4_to_8(io->png);
    if (png_get_valid(io->png, io->info, PNG_INFO_tRNS))
        png_set_tRNS_to_alpha(io->png);
    if (type == PNG_COLOR_TYPE_GRAY_ALPHA ||
        (type == PNG_COLOR_TYPE_GRAY && png_get_valid(io->png, io->info, PNG_INFO_tRNS)))
        png_set_gray_to_rgb(io->png);
    if (depth == 16) {
        const unsigned one = 1;
        if (*(const unsigned char *)&one)
            png_set_swap(io->png); /* PNG is big-endian */
    }
    png_set_interlace_handling(io->png);
    png_read_update_info(io->png, io->info);
    out->width = (int)png_get_image_width(io->png, io->info);
    out->height = (int)png_get_image_height(io->png, io->info);
    out->channels = png_get_channels(io->png, io->info);
    out->bits = png_get_bit_depth(io->png, io->info);
    if (out->channels == 2 || (out->bits != 8 && out->bits != 16)) {
        read_done(io);
        mv_log(MV_LOG_ERROR, "cvshim_png_load", "%s: an unsupported PNG layout (%d channels of %d bits)", path,
               out->channels, out->bits);
        memset(out, 0, sizeof *out);
        return MV_ERR_IO;
    }
    if (header_only) {
        read_done(io);
        return MV_OK;
    }
    const size_t row = png_get_rowbytes(io->png, io->info), h = (size_t)out->height;
    io->pix = malloc(row * h);
    io->rows = malloc(h * sizeof *io->rows);
    if (!io->pix || !io->rows) {
        free(io->pix);
        read_done(io);
        memset(out, 0, sizeof *out);
        return MV_FAIL(MV_ERR_NOMEM, "%s: no memory for %zu bytes of pixels", path, row * h);
    }
    for (size_t y = 0; y < h; y++)
        io->rows[y] = (png_bytep)io->pix + y * row;
    png_read_image(io->png, io->rows);
    png_read_end(io->png, NULL);
    out->pix = io->pix;
    read_done(io);
    return MV_OK;
}

void cvshim_png_free(cvshim_png *img)
{
    if (!img)
        return;
    free(img->pix);
    memset(img, 0, sizeof *img);
}

mv_status cvshim_png_save(const char *path, const void *pix, int width, int height, int channels, int bits)
{
    if (!path || !pix || width <= 0 || height <= 0 || !((bits == 8 && (channels == 1 || channels == 3)) ||
                                                        (bits == 16 && channels == 1)))
        return MV_FAIL(MV_ERR_ARG, "need a path, pixels, a positive size and 8-bit grey or RGB or 16-bit grey");
    /* Whole or absent (common/mv_outfile.h): written to a temporary file
     * renamed over `path`, so a full disk leaves no half-written picture. */
    mv_outfile of;
    char err[700];
    if (mv_outfile_open(&of, path, err, sizeof err) != MV_OK)
        return MV_FAIL(MV_ERR_IO, "%s", err);
    io_state state = {0}, *io = &state;
    io->f = of.f;
    io->png = png_create_write_struct(PNG_LIBPNG_VER_STRING, io, on_error, on_warning);
    io->info = io->png ? png_create_info_struct(io->png) : NULL;
    io->rows = malloc((size_t)height * sizeof *io->rows);
    if (!io->info || !io->rows) {
        png_destroy_write_struct(&io->png, &io->info);
        free(io->rows);
        mv_outfile_abort(&of);
        return MV_FAIL(MV_ERR_NOMEM, "%s: no memory for the PNG writer", path);
    }
    if (setjmp(png_jmpbuf(io->png))) {
        png_destroy_write_struct(&io->png, &io->info);
        free(io->rows);
        /* A write that failed (full disk, file-size limit): the outfile's
         * commit says why, in the same words as every other result file,
         * and removes the temporary. */
        if (ferror(of.f)) {
            mv_outfile_commit(&of, err, sizeof err);
            return MV_FAIL(MV_ERR_IO, "%s", err);
        }
        mv_outfile_abort(&of);
        return MV_FAIL(MV_ERR_IO, "%s: cannot write PNG (%s)", path, io->msg);
    }
    png_init_io(io->png, io->f);
    /* Fast, as imwrite's default was: run-length zlib at level 1. */
    png_set_compression_level(io->png, 1);
    png_set_compression_strategy(io->png, 3 /* Z_RLE */);
    png_set_IHDR(io->png, io->info, (png_uint_32)width, (png_uint_32)height, bits,
                 channels == 1 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(io->png, io->info);
    if (bits == 16) {
        const unsigned one = 1;
        if (*(const unsigned char *)&one)
            png_set_swap(io->png);
    }
    const size_t row = (size_t)width * (size_t)channels * (size_t)(bits / 8);
    for (int y = 0; y < height; y++)
        io->rows[y] = (png_bytep)pix + (size_t)y * row;
    png_write_image(io->png, io->rows);
    png_write_end(io->png, NULL);
    png_destroy_write_struct(&io->png, &io->info);
    free(io->rows);
    if (mv_outfile_commit(&of, err, sizeof err) != MV_OK)
        return MV_FAIL(MV_ERR_IO, "%s", err);
    return MV_OK;
}
