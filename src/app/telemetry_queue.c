#include "app/telemetry_queue.h"

#include <errno.h>
#include <lcm/lcm.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* A record in the ring: this header, the channel name with its NUL, the
 * encoded message, padded to 8 bytes. A header with len 0 (or a tail too
 * short for a header) means "continue at the start of the ring". */
typedef struct {
    uint32_t len;       /* whole record, bytes */
    uint32_t data_len;  /* encoded message, bytes */
    uint32_t chan_len;  /* channel name, NUL included */
    uint32_t pad;
} tq_record;

/* After LCM refuses a message, the next ones are dropped (and counted) for
 * a back-off that doubles up to the maximum: a dead sink then costs the
 * publisher thread a try every few seconds, not one per message. */
#define TQ_BACKOFF_FIRST_S 0.1
#define TQ_BACKOFF_MAX_S 5.0

struct tq {
    tq_publish_fn publish;
    void *ctx;
    int sink_error;             /* errno of the last refusal, 0 none */
    unsigned char *ring;
    size_t cap;
    size_t head, tail, used;    /* used: live records and the waste before a wrap */
    pthread_mutex_t mu;
    pthread_cond_t ready;
    pthread_t thread;
    int stop;
    unsigned long lost;
    unsigned long long log_bytes;
};

static size_t align8(size_t n) { return (n + 7) & ~(size_t)7; }

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Where a record of `need` bytes goes, or -1 if it does not fit now.
 * Called with the lock held; may write a wrap marker. */
static long reserve(tq *q, size_t need)
{
    if (q->used == 0)
        q->head = q->tail = 0;
    if (q->head >= q->tail && !(q->head == q->tail && q->used > 0)) {
        if (q->cap - q->head >= need)
            return (long)q->head;
        if (q->tail > need) { /* wrap: the end of the ring is left unused */
            if (q->cap - q->head >= sizeof(tq_record))
                ((tq_record *)(q->ring + q->head))->len = 0;
            q->used += q->cap - q->head;
            q->head = 0;
            return 0;
        }
        return -1;
    }
    return q->tail - q->head >= need ? (long)q->head : -1;
}

int tq_put(tq *q, const char *channel, int encoded_size, tq_encode_fn encode, const void *msg)
{
    if (!q || encoded_size < 0)
        return -1;
    size_t chan_len = strlen(channel) + 1;
    size_t need = align8(sizeof(tq_record) + chan_len + (size_t)encoded_size);
    pthread_mutex_lock(&q->mu);
    long at = need <= q->cap ? reserve(q, need) : -1;
    int rc = -1;
    if (at >= 0) {
        tq_record *r = (tq_record *)(q->ring + at);
        char *chan = (char *)(r + 1);
        memcpy(chan, channel, chan_len);
        if (encode(chan + chan_len, 0, encoded_size, msg) == encoded_size) {
            r->len = (uint32_t)need;
            r->data_len = (uint32_t)encoded_size;
            r->chan_len = (uint32_t)chan_len;
            q->head = (size_t)at + need;
            q->used += need;
            rc = 0;
            pthread_cond_signal(&q->ready);
        }
    }
    if (rc != 0)
        q->lost++;
    pthread_mutex_unlock(&q->mu);
    return rc;
}

static void *publisher(void *arg)
{
    tq *q = arg;
    double retry_at = 0, backoff = 0;
    pthread_mutex_lock(&q->mu);
    for (;;) {
        while (q->used == 0 && !q->stop)
            pthread_cond_wait(&q->ready, &q->mu);
        if (q->used == 0)
            break; /* stopping, and drained */
        tq_record *r = (tq_record *)(q->ring + q->tail);
        if (q->cap - q->tail < sizeof(tq_record) || r->len == 0) {
            q->used -= q->cap - q->tail;
            q->tail = 0;
            continue;
        }
        pthread_mutex_unlock(&q->mu);

        /* The record stays ours until tail moves past it. */
        const char *chan = (const char *)(r + 1);
        int ok = 0;
        if (now_s() >= retry_at) {
            int e = q->publish(q->ctx, chan, chan + r->chan_len, (unsigned int)r->data_len);
            ok = e == 0;
            if (!ok) {
                pthread_mutex_lock(&q->mu);
                q->sink_error = e;
                pthread_mutex_unlock(&q->mu);
            }
            if (ok) {
                backoff = 0;
            } else {
                backoff = backoff > 0 ? (backoff * 2 < TQ_BACKOFF_MAX_S ? backoff * 2 : TQ_BACKOFF_MAX_S)
                                      : TQ_BACKOFF_FIRST_S;
                retry_at = now_s() + backoff;
            }
        }

        pthread_mutex_lock(&q->mu);
        if (ok) /* as an LCM log holds it: sync, event number, time, two lengths, channel, data */
            q->log_bytes += 4 + 8 + 8 + 4 + 4 + (r->chan_len - 1) + (unsigned long long)r->data_len;
        else
            q->lost++;
        q->tail += r->len;
        q->used -= r->len;
    }
    pthread_mutex_unlock(&q->mu);
    return NULL;
}

static int lcm_sink(void *ctx, const char *channel, const void *data, unsigned len)
{
    return lcm_publish(ctx, channel, data, len) == 0 ? 0 : EIO; /* LCM does not say why */
}

mv_status tq_open(void *lcm, size_t capacity_bytes, tq **out)
{
    if (!lcm)
        return MV_FAIL(MV_ERR_ARG, "need an LCM instance");
    return tq_open_sink(lcm_sink, lcm, capacity_bytes, out);
}

mv_status tq_open_sink(tq_publish_fn publish, void *ctx, size_t capacity_bytes, tq **out)
{
    if (!publish || !out || capacity_bytes < 4096)
        return MV_FAIL(MV_ERR_ARG, "need a sink and a ring of at least 4 KiB");
    tq *q = calloc(1, sizeof *q);
    if (!q)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the telemetry queue");
    q->cap = capacity_bytes & ~(size_t)7;
    q->ring = malloc(q->cap);
    q->publish = publish;
    q->ctx = ctx;
    if (!q->ring) {
        free(q);
        return MV_FAIL(MV_ERR_NOMEM, "no memory for a %zu-byte telemetry ring", capacity_bytes);
    }
    pthread_mutex_init(&q->mu, NULL);
    pthread_cond_init(&q->ready, NULL);
    if (pthread_create(&q->thread, NULL, publisher, q) != 0) {
        pthread_cond_destroy(&q->ready);
        pthread_mutex_destroy(&q->mu);
        free(q->ring);
        free(q);
        return MV_FAIL(MV_ERR_IO, "cannot start the telemetry thread");
    }
    *out = q;
    return MV_OK;
}

void tq_close(tq *q, unsigned long *lost, unsigned long long *log_bytes)
{
    if (!q)
        return;
    pthread_mutex_lock(&q->mu);
    q->stop = 1;
    pthread_cond_signal(&q->ready);
    pthread_mutex_unlock(&q->mu);
    pthread_join(q->thread, NULL);
    if (lost)
        *lost = q->lost;
    if (log_bytes)
        *log_bytes = q->log_bytes;
    pthread_cond_destroy(&q->ready);
    pthread_mutex_destroy(&q->mu);
    free(q->ring);
    free(q);
}

unsigned long tq_lost(tq *q)
{
    pthread_mutex_lock(&q->mu);
    unsigned long n = q->lost;
    pthread_mutex_unlock(&q->mu);
    return n;
}

int tq_sink_error(tq *q)
{
    pthread_mutex_lock(&q->mu);
    int e = q->sink_error;
    pthread_mutex_unlock(&q->mu);
    return e;
}

size_t tq_pending_bytes(tq *q)
{
    pthread_mutex_lock(&q->mu);
    size_t n = q->used;
    pthread_mutex_unlock(&q->mu);
    return n;
}

unsigned long long tq_log_bytes(tq *q)
{
    pthread_mutex_lock(&q->mu);
    unsigned long long n = q->log_bytes;
    pthread_mutex_unlock(&q->mu);
    return n;
}
