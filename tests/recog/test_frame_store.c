/* The frame store: order, the ring dropping the oldest, sizes, pyramids. */
#include "mv_test.h"

#include <string.h>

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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frames_come_back_in_order),
        cmocka_unit_test(test_a_full_ring_drops_the_oldest),
        cmocka_unit_test(test_sizes_are_checked),
        cmocka_unit_test(test_cached_pyramids_equal_fresh_ones_along_a_walk),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
