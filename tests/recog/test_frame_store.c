/* The frame store: order, the ring dropping the oldest, sizes, pyramids. */
#include "mv_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "recog/frame_store.h"

static frame_store_params small(int capacity)
{
    frame_store_params p = frame_store_params_default();
    p.capacity = capacity;
    p.max_width = 32;
    p.max_height = 24;
    p.pyr_levels = 3;
    return p;
}

static void push_value(frame_store *fs, int value, int w, int h, mv_status expect)
{
    uint8_t g[32 * 24];
    uint16_t d[32 * 24];
    memset(g, value, sizeof g);
    for (int i = 0; i < 32 * 24; i++)
        d[i] = (uint16_t)(1000 + value);
    assert_int_equal(frame_store_push(fs, g, d, w, h, value * 0.2), expect);
}

static void test_frames_come_back_in_order(void **state)
{
    frame_store fs;
    frame_store_params p = small(5);
    assert_int_equal(frame_store_init(&fs, &p), MV_OK);
    for (int k = 0; k < 3; k++)
        push_value(&fs, 10 + k, 32, 24, MV_OK);
    assert_int_equal(frame_store_count(&fs), 3);
    for (int t = 0; t < 3; t++) {
        mv_image_u8 g = frame_store_grey(&fs, t);
        mv_image_u16 d = frame_store_depth(&fs, t);
        assert_int_equal(mv_image_u8_at(&g, 5, 5), 10 + t);
        assert_int_equal(mv_image_u16_at(&d, 31, 23), 1010 + t);
        assert_near(frame_store_stamp_s(&fs, t), (10 + t) * 0.2, 1e-12);
    }
    frame_store_destroy(&fs);
}

static void test_a_full_ring_drops_the_oldest(void **state)
{
    frame_store fs;
    frame_store_params p = small(4);
    assert_int_equal(frame_store_init(&fs, &p), MV_OK);
    unsigned long before = alloc_count();
    for (int k = 0; k < 7; k++)
        push_value(&fs, k, 32, 24, MV_OK);
    assert_int_equal(frame_store_count(&fs), 4);
    for (int t = 0; t < 4; t++) {
        mv_image_u8 g = frame_store_grey(&fs, t);
        assert_int_equal(mv_image_u8_at(&g, 0, 0), 3 + t);
    }
    const pyr *py = NULL;
    assert_int_equal(frame_store_pyr(&fs, 2, &py), MV_OK);
    assert_int_equal(py->levels, 1); /* 16x12 is below the pyramid's 16 px minimum side */
    assert_int_equal(py->level[0].data[0], 5);
    assert_int_equal(alloc_count(), before);
    frame_store_destroy(&fs);
}

static void test_sizes_are_checked(void **state)
{
    frame_store fs;
    frame_store_params p = small(4);
    assert_int_equal(frame_store_init(&fs, &p), MV_OK);
    push_value(&fs, 1, 33, 24, MV_ERR_ARG); /* larger than the store */
    push_value(&fs, 1, 16, 12, MV_OK);      /* smaller is fine */
    push_value(&fs, 1, 32, 24, MV_ERR_ARG); /* but all alike */
    mv_image_u8 g = frame_store_grey(&fs, 0);
    assert_int_equal(g.width, 16);
    frame_store_clear(&fs);
    assert_int_equal(frame_store_count(&fs), 0);
    push_value(&fs, 1, 32, 24, MV_OK);
    const pyr *py;
    assert_int_equal(frame_store_pyr(&fs, 1, &py), MV_ERR_ARG);
    frame_store_destroy(&fs);
    frame_store_destroy(NULL);
    p.capacity = 1;
    assert_int_equal(frame_store_init(&fs, &p), MV_ERR_ARG);
}

/* The pyramid cache (2 entries) hands out, for every frame pair of a walk
 * through the store, the same levels as a pyramid built alone from that
 * frame, and both of the pair stay valid; walking again (the fine stage
 * after the coarse one) and after the ring wrapped gives them again. */
static void test_cached_pyramids_equal_fresh_ones_along_a_walk(void **state)
{
    frame_store fs;
    frame_store_params p = small(5);
    p.max_width = 64;
    p.max_height = 48;
    assert_int_equal(frame_store_init(&fs, &p), MV_OK);
    assert_int_equal(p.pyr_cache, 2);
    static uint8_t g[64 * 48];
    pyr_params pp = pyr_params_default();
    pp.max_width = 64;
    pp.max_height = 48;
    pp.max_levels = 3;
    pyr fresh;
    assert_int_equal(pyr_init(&fresh, &pp), MV_OK);
    for (int k = 0; k < 7; k++) {
        for (int i = 0; i < 64 * 48; i++)
            g[i] = (uint8_t)(i * (k + 3) + (i / 64) * 7);
        assert_int_equal(frame_store_push(&fs, g, NULL, 64, 48, k), MV_OK);
        if (k != 3 && k != 6)
            continue;
        for (int pass = 0; pass < 2; pass++) {
            const pyr *prev = NULL, *next = NULL;
            assert_int_equal(frame_store_pyr(&fs, 0, &prev), MV_OK);
            for (int t = 1; t < frame_store_count(&fs); t++) {
                assert_int_equal(frame_store_pyr(&fs, t, &next), MV_OK);
                const pyr *pair[2] = {prev, next};
                for (int j = 0; j < 2; j++) {
                    mv_image_u8 src = frame_store_grey(&fs, t - 1 + j);
                    assert_int_equal(pyr_build(&fresh, &src), MV_OK);
                    assert_int_equal(pair[j]->levels, fresh.levels);
                    /* Level 0 is the frame, decoded for the pyramid. */
                    for (int y = 0; y < src.height; y++)
                        assert_memory_equal(pair[j]->level[0].data + (size_t)y * pair[j]->level[0].stride,
                                            src.data + (size_t)y * src.stride, (size_t)src.width);
                    for (int l = 1; l < fresh.levels; l++)
                        for (int y = 0; y < fresh.level[l].height; y++)
                            assert_memory_equal(pair[j]->level[l].data + (size_t)y * pair[j]->level[l].stride,
                                                fresh.level[l].data + (size_t)y * fresh.level[l].stride,
                                                (size_t)fresh.level[l].width);
                }
                prev = next;
            }
        }
    }
    pyr_destroy(&fresh);
    frame_store_destroy(&fs);
}

/* A synthetic exploration at 640x480: a textured static scene with sensor
 * noise (grey +-3 levels, depth +-2 mm, a few holes that come and go) and a
 * bar that sweeps across it (the arm: grey and depth far from the
 * reference). Deterministic. */
enum { SW = 640, SH = 480, SFRAMES = 101 };

static uint32_t rng_next(uint32_t *s)
{
    *s ^= *s << 13, *s ^= *s >> 17, *s ^= *s << 5;
    return *s;
}

static void synth_frame(int t, uint8_t *g, uint16_t *d, uint32_t *rng)
{
    const int bar_x = 100 + 4 * t, bar_y = 150 + (t % 20);
    for (int y = 0; y < SH; y++)
        for (int x = 0; x < SW; x++) {
            const size_t i = (size_t)y * SW + x;
            const uint32_t r = rng_next(rng);
            int gv = 60 + ((x / 8 + y / 8) % 2) * 90 + (x * 7 + y * 3) % 40 + (int)(r % 7) - 3;
            int dv = 700 + y / 2 + (int)((r >> 8) % 5) - 2;
            if ((r >> 16) % 400 == 0)
                dv = 0; /* a hole */
            if (x >= bar_x && x < bar_x + 40 && y >= bar_y && y < bar_y + 150) {
                gv = 220 - (y - bar_y) / 2;
                dv = 450 + (x - bar_x);
            }
            g[i] = (uint8_t)(gv < 0 ? 0 : gv > 255 ? 255 : gv);
            d[i] = (uint16_t)dv;
        }
}

/* Resident bytes of this process now (/proc/self/statm). */
static size_t resident_bytes(void)
{
    FILE *f = fopen("/proc/self/statm", "r");
    assert_non_null(f);
    unsigned long size = 0, rss = 0;
    assert_int_equal(fscanf(f, "%lu %lu", &size, &rss), 2);
    fclose(f);
    return (size_t)rss * (size_t)sysconf(_SC_PAGESIZE);
}

/* The store holds what its frames need, not their worst case: on a run like
 * the simulator's (a still camera, most of the scene still), every frame
 * comes back exactly, the frames take less than half of the 3 bytes a pixel
 * they would as they are, and the process's resident memory grows by that
 * and not by the room reserved for every slot. A frame of noise is kept as
 * it is, and still comes back exactly. */
static void test_the_store_takes_what_its_frames_need(void **state)
{
    frame_store fs;
    frame_store_params p = frame_store_params_default();
    assert_int_equal(p.capacity, SFRAMES);
    assert_int_equal(frame_store_init(&fs, &p), MV_OK);
    const size_t px = (size_t)SW * SH, raw = (size_t)SFRAMES * px * 3;
    uint8_t *g = malloc(px);
    uint16_t *d = malloc(px * sizeof *d);
    assert_non_null(g);
    assert_non_null(d);
    /* Every buffer of the test touched before the count starts. */
    memset(g, 1, px);
    memset(d, 1, px * sizeof *d);
    uint32_t rng = 12345;
    const size_t rss0 = resident_bytes();
    unsigned long allocs = alloc_count();
    for (int t = 0; t < SFRAMES; t++) {
        synth_frame(t, g, d, &rng);
        assert_int_equal(frame_store_push(&fs, g, d, SW, SH, t * 0.2), MV_OK);
    }
    assert_int_equal(alloc_count(), allocs); /* pushing allocates nothing */
    const size_t grown = resident_bytes() - (rss0 < resident_bytes() ? rss0 : resident_bytes());
    const size_t held = frame_store_frame_bytes(&fs);
    print_message("frames: %.1f MB held (as they are: %.1f MB), resident memory grew %.1f MB\n", held / 1e6,
                  raw / 1e6, grown / 1e6);
    assert_true(held < raw / 2);
    assert_true(grown <= held + (4u << 20));
    /* The decode caches are a few frames' worth, whatever the capacity. */
    assert_true(frame_store_fixed_bytes(&fs) <= 8 * px);

    /* Every frame exactly, through views and pixel by pixel. */
    rng = 12345;
    uint32_t pick = 777;
    for (int t = 0; t < SFRAMES; t++) {
        synth_frame(t, g, d, &rng);
        mv_image_u8 gv = frame_store_grey(&fs, t);
        mv_image_u16 dv = frame_store_depth(&fs, t);
        assert_memory_equal(gv.data, g, px);
        assert_memory_equal(dv.data, d, px * sizeof *d);
        for (int k = 0; k < 200; k++) {
            const int x = (int)(rng_next(&pick) % SW), y = (int)(rng_next(&pick) % SH);
            assert_int_equal(frame_store_depth_at(&fs, t, x, y), d[(size_t)y * SW + x]);
        }
        for (int y = 150; y < 320; y += 13) /* across the bar: the exceptions */
            for (int x = 0; x < SW; x++)
                assert_int_equal(frame_store_depth_at(&fs, t, x, y), d[(size_t)y * SW + x]);
    }

    /* Noise everywhere: kept as it is (the ring drops frame 0, the reference). */
    for (size_t i = 0; i < px; i++) {
        g[i] = (uint8_t)rng_next(&rng);
        d[i] = (uint16_t)rng_next(&rng);
    }
    const size_t before = frame_store_frame_bytes(&fs);
    assert_int_equal(frame_store_push(&fs, g, d, SW, SH, 99.0), MV_OK);
    mv_image_u8 gv = frame_store_grey(&fs, SFRAMES - 1);
    mv_image_u16 dv = frame_store_depth(&fs, SFRAMES - 1);
    assert_memory_equal(gv.data, g, px);
    assert_memory_equal(dv.data, d, px * sizeof *d);
    assert_int_equal(frame_store_depth_at(&fs, SFRAMES - 1, 17, 33), d[33 * SW + 17]);
    assert_true(frame_store_frame_bytes(&fs) <= before + px * 3);
    free(g);
    free(d);
    frame_store_destroy(&fs);
}

/* An odd width (rows start in the middle of a code byte): pixel by pixel
 * reads agree with the frame, exceptions included. */
static void test_odd_widths_read_back_pixel_by_pixel(void **state)
{
    frame_store fs;
    frame_store_params p = small(3);
    p.max_width = 64;
    p.max_height = 48;
    assert_int_equal(frame_store_init(&fs, &p), MV_OK);
    static uint8_t g[63 * 47];
    static uint16_t d[3][63 * 47];
    uint32_t rng = 99;
    for (int t = 0; t < 3; t++) {
        for (int i = 0; i < 63 * 47; i++) {
            const uint32_t r = rng_next(&rng);
            g[i] = (uint8_t)(100 + (r & 3));
            /* mostly noise; one pixel in 8 far off, one in 32 very far */
            d[t][i] = (uint16_t)(t == 0 ? 900 : 900 + (int)((r >> 4) & 7) - 3 + ((r >> 8) % 8 == 0) * 60 +
                                                 ((r >> 12) % 32 == 0) * 900);
        }
        assert_int_equal(frame_store_push(&fs, g, d[t], 63, 47, t), MV_OK);
    }
    for (int t = 0; t < 3; t++)
        for (int y = 0; y < 47; y++)
            for (int x = 0; x < 63; x++)
                assert_int_equal(frame_store_depth_at(&fs, t, x, y), d[t][y * 63 + x]);
    frame_store_destroy(&fs);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frames_come_back_in_order),
        cmocka_unit_test(test_a_full_ring_drops_the_oldest),
        cmocka_unit_test(test_sizes_are_checked),
        cmocka_unit_test(test_cached_pyramids_equal_fresh_ones_along_a_walk),
        cmocka_unit_test(test_the_store_takes_what_its_frames_need),
        cmocka_unit_test(test_odd_widths_read_back_pixel_by_pixel),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
