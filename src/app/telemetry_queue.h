/* The telemetry queue: messages are encoded into a byte ring taken at open,
 * and one publisher thread hands them to LCM. The control loop never waits
 * on a sink: a slow, failing or unreachable one (a full disk, a TCP peer that
 * does not answer) costs it nothing but dropped messages, which are counted.
 * One thread puts; messages leave in the order they were put. */
#ifndef MV_APP_TELEMETRY_QUEUE_H
#define MV_APP_TELEMETRY_QUEUE_H

#include <stddef.h>

#include "common/mv_status.h"

typedef struct tq tq;

/* lcm_gen's <type>_encode(buf, offset, maxlen, msg): bytes written, or < 0. */
typedef int (*tq_encode_fn)(void *buf, int offset, int maxlen, const void *msg);
/* Hands one message to the sink: 0 when it took it, else an errno value
 * (EIO when the sink does not say why). Called from the publisher thread. */
typedef int (*tq_publish_fn)(void *ctx, const char *channel, const void *data, unsigned len);

/* `lcm` is an lcm_t (borrowed: the caller destroys it after tq_close). */
mv_status tq_open(void *lcm, size_t capacity_bytes, tq **out);
/* The same over any sink (ctx borrowed until tq_close). */
mv_status tq_open_sink(tq_publish_fn publish, void *ctx, size_t capacity_bytes, tq **out);
/* Drains what is queued (a failing sink drains fast: see the back-off in
 * telemetry_queue.c), stops the thread and frees the ring; then reports the
 * final tq_lost and tq_log_bytes (either pointer may be NULL). Accepts NULL. */
void tq_close(tq *q, unsigned long *lost, unsigned long long *log_bytes);
/* Queues one message. Returns 0, or -1 when it was dropped (the ring is
 * full, or it would not fit at all). Allocates nothing. */
int tq_put(tq *q, const char *channel, int encoded_size, tq_encode_fn encode, const void *msg);
/* Messages lost so far: dropped at tq_put, refused by LCM, or skipped while
 * backing off from a failing sink. */
unsigned long tq_lost(tq *q);
/* Why the sink last refused a message (an errno value), 0 if it never did:
 * with tq_lost > 0 and this 0, messages were dropped with the ring full. */
int tq_sink_error(tq *q);
/* Bytes queued and not yet handed to LCM (0: drained). */
size_t tq_pending_bytes(tq *q);
/* Bytes LCM accepted, counted as they take in an LCM log file. */
unsigned long long tq_log_bytes(tq *q);

#endif
