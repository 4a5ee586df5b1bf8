/* Dynamixel bus transactions over libserialport. Every blocking call has a
 * timeout (libserialport's sp_blocking_read/write take one in ms), every
 * retry loop is bounded, and a port error latches the bus into a failed state
 * so nothing is retried forever. */
#include "drivers/dxl_bus.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <libserialport.h>

#include "common/mv_clock.h"
#include "drivers/dxl_proto.h"

struct dxl_bus {
    dxl_bus_params p;
    char port_name[128];
    struct sp_port *port;
    int failed;                 /* the port went away: every call fails */
    dxl_bus_stats stats;
    char fault[200];
    int latency_timer_ms;       /* the adapter's, -1 unknown */
    uint8_t tx[DXL_MAX_PACKET];
    size_t tx_n;                /* bytes of the packet last sent */
    int echo_seen;              /* its echo has been skipped */
    int rx_cut;                 /* the last receive timed out part-way into a packet */
    uint8_t rx[2 * DXL_MAX_PACKET];
    dxl_packet reply;
};

typedef enum { RX_OK, RX_TIMEOUT, RX_CORRUPT, RX_PORT } rx_result;

static unsigned ms_of(double s)
{
    double ms = ceil(s * 1000.0);
    return ms < 1 ? 1u : ms > 60000 ? 60000u : (unsigned)ms;
}

/* The USB-serial adapter's latency timer for `port`: the tty's name (after
 * symlinks such as /dev/serial/by-id/...) under SYSFS/bus/usb-serial. */
static int read_latency_timer(const char *root, const char *port, char *path, size_t cap)
{
    char real[PATH_MAX];
    const char *dev = realpath(port, real) ? real : port;
    const char *tty = strrchr(dev, '/');
    tty = tty ? tty + 1 : dev;
    snprintf(path, cap, "%s/bus/usb-serial/devices/%s/latency_timer", root ? root : "/sys", tty);
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    int ms = -1;
    if (fscanf(f, "%d", &ms) != 1)
        ms = -1;
    fclose(f);
    return ms;
}

int dxl_bus_latency_timer_ms(const dxl_bus *b) { return b ? b->latency_timer_ms : -1; }

mv_status dxl_bus_open(const dxl_bus_params *p, dxl_bus **out)
{
    if (!p || !out || !p->port || (p->protocol != 1 && p->protocol != 2) || p->baud <= 0 || !(p->reply_timeout_s > 0))
        return MV_FAIL(MV_ERR_ARG, "need a port, a protocol (1 or 2), a baud rate and a reply timeout");
    *out = NULL;
    dxl_bus *b = calloc(1, sizeof *b);
    if (!b)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the bus");
    b->p = *p;
    b->p.sysfs_root = NULL; /* not kept: only read here */
    snprintf(b->port_name, sizeof b->port_name, "%s", p->port);
    b->p.port = b->port_name;
    char lt_path[PATH_MAX + 64];
    b->latency_timer_ms = read_latency_timer(p->sysfs_root, p->port, lt_path, sizeof lt_path);
    if (sp_get_port_by_name(p->port, &b->port) != SP_OK) {
        free(b);
        return MV_FAIL(MV_ERR_DEVICE, "no serial port %s", p->port);
    }
    if (sp_open(b->port, SP_MODE_READ_WRITE) != SP_OK) {
        char *msg = sp_last_error_message();
        MV_FAIL(MV_ERR_DEVICE, "cannot open %s: %s", p->port, msg ? msg : "unknown error");
        sp_free_error_message(msg);
        sp_free_port(b->port);
        free(b);
        return MV_ERR_DEVICE;
    }
    /* 8N1, no flow control: what every Dynamixel bus and the ArbotiX-M use. */
    if (sp_set_baudrate(b->port, p->baud) != SP_OK || sp_set_bits(b->port, 8) != SP_OK ||
        sp_set_parity(b->port, SP_PARITY_NONE) != SP_OK || sp_set_stopbits(b->port, 1) != SP_OK ||
        sp_set_flowcontrol(b->port, SP_FLOWCONTROL_NONE) != SP_OK) {
        sp_close(b->port);
        sp_free_port(b->port);
        free(b);
        return MV_FAIL(MV_ERR_DEVICE, "cannot set %s to %d baud 8N1", p->port, p->baud);
    }
    if (b->latency_timer_ms > 1)
        MV_WARN("%s: the USB-serial adapter's latency timer is %d ms: it holds every reply that long before "
                "passing it on, which slows each tick. Set it to 1 ms: echo 1 | sudo tee %s "
                "(hardware/README.md has a udev rule that keeps it)",
                p->port, b->latency_timer_ms, lt_path);
    *out = b;
    return MV_OK;
}

void dxl_bus_close(dxl_bus *b)
{
    if (!b)
        return;
    if (b->port) {
        sp_close(b->port);
        sp_free_port(b->port);
    }
    free(b);
}

const char *dxl_bus_fault(const dxl_bus *b) { return b ? b->fault : "no bus"; }
dxl_bus_stats dxl_bus_get_stats(const dxl_bus *b) { return b->stats; }
int dxl_bus_protocol(const dxl_bus *b) { return b->p.protocol; }

void dxl_bus_error_str(const dxl_bus *b, uint8_t error, char *out, unsigned cap)
{
    if (b->p.protocol == 1)
        dxl1_error_str(error, out, cap);
    else
        dxl2_error_str(error, out, cap);
}

static mv_status port_failed(dxl_bus *b, const char *what)
{
    b->failed = 1;
    snprintf(b->fault, sizeof b->fault, "serial port %s failed while %s (unplugged?)", b->port_name, what);
    return MV_ERR_DEVICE;
}

static size_t encode(dxl_bus *b, uint8_t id, uint8_t inst, const uint8_t *params, size_t n)
{
    return b->p.protocol == 1 ? dxl1_encode(b->tx, sizeof b->tx, id, inst, params, n)
                              : dxl2_encode(b->tx, sizeof b->tx, id, inst, params, n);
}

static int send_packet(dxl_bus *b, size_t n)
{
    /* Stale bytes (a late reply to an earlier attempt) must not be taken for
     * the answer to this one. */
    if (sp_flush(b->port, SP_BUF_INPUT) != SP_OK)
        return -1;
    enum sp_return w = sp_blocking_write(b->port, b->tx, n, ms_of(b->p.reply_timeout_s + n * 10.0 / b->p.baud));
    if (w < 0)
        return -1;
    b->stats.packets_sent++;
    b->tx_n = n;
    b->echo_seen = 0;
    return (size_t)w == n ? 1 : 0;
}

/* Waits for one status packet from `id` (or any ID when id < 0). Packets from
 * other IDs are skipped: on a shared bus they are late answers to others. */
static rx_result receive(dxl_bus *b, int id)
{
    size_t have = 0, need = b->p.protocol == 1 ? 6 : 11;
    double deadline = mv_clock_now_s() + b->p.reply_timeout_s;
    b->rx_cut = 0;
    for (;;) {
        if (need > sizeof b->rx)
            need = sizeof b->rx;
        if (have < need) {
            double left = deadline - mv_clock_now_s();
            b->rx_cut = have > 0;
            if (left <= 0)
                return RX_TIMEOUT;
            int r = sp_blocking_read(b->port, b->rx + have, need - have, ms_of(left));
            if (r < 0)
                return RX_PORT;
            /* sp_blocking_read returns fewer bytes than asked only on timeout,
             * but a partial read may also be the serial driver's chunking:
             * keep going until the deadline. */
            if (r == 0)
                return RX_TIMEOUT;
            have += (size_t)r;
            if (have < need)
                continue;
        }
        size_t used = 0, more = need;
        dxl_pkt_result d = b->p.protocol == 1 ? dxl1_decode_status(b->rx, have, &b->reply, &used, &more)
                                              : dxl2_decode(b->rx, have, &b->reply, &used, &more);
        if (d == DXL_PKT_NEED_MORE) {
            if (used) { /* noise before a header */
                memmove(b->rx, b->rx + used, have - used);
                have -= used;
                more -= used;
            }
            need = more > have ? more : have + 1;
            continue;
        }
        if (d != DXL_PKT_OK) {
            b->stats.corrupt++;
            return RX_CORRUPT;
        }
        /* Our own packet echoed by a half-duplex adapter: not the answer. In
         * 2.0 any instruction packet is one; a 1.0 status packet has no
         * field that tells, so the echo is known by being byte for byte
         * what was just sent, and only the first such packet is skipped. */
        const int p1_echo = b->p.protocol == 1 && !b->echo_seen && used >= b->tx_n &&
                            memcmp(b->rx + used - b->tx_n, b->tx, b->tx_n) == 0;
        if (p1_echo || (b->p.protocol == 2 && b->reply.inst != DXL_INST_STATUS)) {
            b->echo_seen = 1;
            memmove(b->rx, b->rx + used, have - used);
            have -= used;
            /* The answer may already be in the buffer behind the echo. */
            need = have > 0 ? have : (b->p.protocol == 1 ? 6 : 11);
            continue;
        }
        if (id >= 0 && b->reply.id != id) {
            b->stats.wrong_id++;
            memmove(b->rx, b->rx + used, have - used);
            have -= used;
            need = have > 0 ? have : (b->p.protocol == 1 ? 6 : 11);
            continue;
        }
        b->stats.replies++;
        return RX_OK;
    }
}

/* One request with bounded retries; the reply is left in b->reply. */
static mv_status transact(dxl_bus *b, size_t n, int id, const char *what)
{
    if (b->failed)
        return MV_ERR_DEVICE;
    if (n == 0)
        return MV_FAIL(MV_ERR_ARG, "%s: the packet does not fit", what);
    int timeouts = 0, corrupt = 0, cut = 0;
    const unsigned long wrong_before = b->stats.wrong_id;
    for (int attempt = 0; attempt <= b->p.retries; attempt++) {
        if (attempt)
            b->stats.retries++;
        int s = send_packet(b, n);
        if (s < 0)
            return port_failed(b, "writing");
        if (s == 0) {
            timeouts++;
            b->stats.timeouts++;
            continue;
        }
        rx_result r = receive(b, id);
        if (r == RX_OK)
            return MV_OK;
        if (r == RX_PORT)
            return port_failed(b, "reading");
        if (r == RX_TIMEOUT) {
            timeouts++;
            cut += b->rx_cut;
            b->stats.timeouts++;
        } else {
            corrupt++;
        }
    }
    if (corrupt) {
        snprintf(b->fault, sizeof b->fault, "%s of ID %d: %d corrupt and %d missing replies in %d attempts", what,
                 id, corrupt, timeouts, b->p.retries + 1);
        return MV_ERR_DEVICE;
    }
    /* What came instead tells a wiring or ID conflict (answers from another
     * ID) and a baud or latency problem (packets cut short) from silence. */
    const unsigned long wrong = b->stats.wrong_id - wrong_before;
    char why[80] = "";
    if (wrong && cut)
        snprintf(why, sizeof why, " (%lu packets from other IDs, %d cut short)", wrong, cut);
    else if (wrong)
        snprintf(why, sizeof why, " (%lu packets from other IDs instead)", wrong);
    else if (cut)
        snprintf(why, sizeof why, " (%d cut short)", cut);
    snprintf(b->fault, sizeof b->fault, "%s of ID %d: no reply in %d attempts of %.0f ms%s", what, id,
             b->p.retries + 1, b->p.reply_timeout_s * 1000, why);
    return MV_ERR_TIMEOUT;
}

mv_status dxl_bus_read(dxl_bus *b, int id, uint16_t addr, uint16_t len, uint8_t *out, uint8_t *error)
{
    if (!b || !out || id < 0 || id > 252 || len == 0 || len > 64)
        return MV_FAIL(MV_ERR_ARG, "bad read of %d bytes from ID %d", len, id);
    if (b->p.bridge == DXL_BRIDGE_ARBOTIX && len > 2)
        return MV_FAIL(MV_ERR_ARG, "the ArbotiX-M forwards reads of 1 or 2 bytes only, not %d", len);
    uint8_t params[4];
    size_t n;
    if (b->p.protocol == 1) {
        params[0] = (uint8_t)addr;
        params[1] = (uint8_t)len;
        n = encode(b, (uint8_t)id, DXL_INST_READ, params, 2);
    } else {
        dxl_put_le(params, addr, 2);
        dxl_put_le(params + 2, len, 2);
        n = encode(b, (uint8_t)id, DXL_INST_READ, params, 4);
    }
    mv_status s = transact(b, n, id, "read");
    if (s != MV_OK)
        return s;
    if (b->reply.n_params != len) {
        b->stats.corrupt++;
        snprintf(b->fault, sizeof b->fault, "read of ID %d: %d bytes back, asked for %d", id, b->reply.n_params, len);
        return MV_ERR_DEVICE;
    }
    memcpy(out, b->reply.params, len);
    if (error)
        *error = b->reply.error;
    return MV_OK;
}

mv_status dxl_bus_write(dxl_bus *b, int id, uint16_t addr, const uint8_t *data, uint16_t len, uint8_t *error)
{
    if (!b || !data || id < 0 || id > 252 || len == 0 || len > 64)
        return MV_FAIL(MV_ERR_ARG, "bad write of %d bytes to ID %d", len, id);
    if (b->p.bridge == DXL_BRIDGE_ARBOTIX && len > 2)
        return MV_FAIL(MV_ERR_ARG, "the ArbotiX-M forwards writes of 1 or 2 bytes only, not %d", len);
    uint8_t params[2 + 64];
    size_t a = b->p.protocol == 1 ? 1 : 2;
    dxl_put_le(params, addr, (int)a);
    memcpy(params + a, data, len);
    size_t n = encode(b, (uint8_t)id, DXL_INST_WRITE, params, a + len);
    mv_status s = transact(b, n, id, "write");
    if (s == MV_OK && error)
        *error = b->reply.error;
    return s;
}

mv_status dxl_bus_reboot(dxl_bus *b, int id, uint8_t *error)
{
    if (!b || id < 0 || id > 252)
        return MV_FAIL(MV_ERR_ARG, "bad ID %d", id);
    if (b->p.protocol != 2 || b->p.bridge != DXL_BRIDGE_DIRECT)
        return MV_FAIL(MV_ERR_UNSUPPORTED, "REBOOT is a protocol 2.0 instruction, sent straight to the servo");
    mv_status s = transact(b, encode(b, (uint8_t)id, DXL_INST_REBOOT, NULL, 0), id, "reboot");
    if (s == MV_OK && error)
        *error = b->reply.error;
    return s;
}

mv_status dxl_bus_ping(dxl_bus *b, int id, int *model_number, uint8_t *error)
{
    if (!b || id < 0 || id > 252)
        return MV_FAIL(MV_ERR_ARG, "bad ID %d", id);
    uint8_t m[2], e = 0;
    mv_status s;
    if (b->p.protocol == 2 && b->p.bridge == DXL_BRIDGE_DIRECT) {
        /* 2.0 PING answers model number (2) and firmware version (1). */
        s = transact(b, encode(b, (uint8_t)id, DXL_INST_PING, NULL, 0), id, "ping");
        if (s != MV_OK)
            return s;
        if (b->reply.n_params < 2) {
            snprintf(b->fault, sizeof b->fault, "ping of ID %d: short reply", id);
            return MV_ERR_DEVICE;
        }
        memcpy(m, b->reply.params, 2);
        e = b->reply.error;
    } else {
        /* 1.0 PING returns no data, and the ArbotiX-M does not forward it:
         * reading the model number both finds the servo and names it. */
        s = dxl_bus_read(b, id, 0, 2, m, &e);
        if (s != MV_OK)
            return s;
    }
    if (model_number)
        *model_number = (int)dxl_get_le(m, 2);
    if (error)
        *error = e;
    return MV_OK;
}

mv_status dxl_bus_sync_write(dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids, const uint8_t *data,
                             int n)
{
    if (!b || !ids || !data || n <= 0 || len == 0)
        return MV_FAIL(MV_ERR_ARG, "bad sync write");
    if (b->failed)
        return MV_ERR_DEVICE;
    size_t k = b->p.protocol == 1
                   ? dxl1_encode_sync_write(b->tx, sizeof b->tx, (uint8_t)addr, (uint8_t)len, ids, data, (size_t)n)
                   : dxl2_encode_sync_write(b->tx, sizeof b->tx, addr, len, ids, data, (size_t)n);
    if (k == 0)
        return MV_FAIL(MV_ERR_ARG, "sync write of %d x %d bytes does not fit a packet", n, len);
    int s = send_packet(b, k);
    if (s < 0)
        return port_failed(b, "writing");
    if (s == 0) {
        b->stats.timeouts++;
        snprintf(b->fault, sizeof b->fault, "sync write: the port did not take the packet in time");
        return MV_ERR_TIMEOUT;
    }
    return MV_OK;
}

mv_status dxl_bus_sync_read(dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids, int n, uint8_t *out,
                            int *answered, uint8_t *errors)
{
    if (!b || !ids || !out || n <= 0 || n > 32 || len == 0 || len > 8)
        return MV_FAIL(MV_ERR_ARG, "bad sync read");
    if (b->failed)
        return MV_ERR_DEVICE;
    int all = 1;
    for (int i = 0; i < n; i++) {
        if (answered)
            answered[i] = 0;
        if (errors)
            errors[i] = 0;
    }
    if (b->p.protocol == 2 && b->p.bridge == DXL_BRIDGE_DIRECT) {
        /* SYNC_READ: one request, then one status packet per ID in order. */
        for (int attempt = 0; attempt <= b->p.retries; attempt++) {
            size_t k = dxl2_encode_sync_read(b->tx, sizeof b->tx, addr, len, ids, (size_t)n);
            int s = send_packet(b, k);
            if (s < 0)
                return port_failed(b, "writing");
            all = s > 0;
            for (int i = 0; all && i < n; i++) {
                if (answered && answered[i])
                    continue;
                rx_result r = receive(b, ids[i]);
                if (r == RX_PORT)
                    return port_failed(b, "reading");
                if (r != RX_OK || b->reply.n_params != len) {
                    all = 0;
                    if (r == RX_TIMEOUT)
                        b->stats.timeouts++;
                    break;
                }
                memcpy(out + (size_t)i * len, b->reply.params, len);
                if (answered)
                    answered[i] = 1;
                if (errors)
                    errors[i] = b->reply.error;
            }
            if (all)
                return MV_OK;
            b->stats.retries++;
        }
        snprintf(b->fault, sizeof b->fault, "sync read at %d: not every servo answered", addr);
        return MV_ERR_TIMEOUT;
    }
    if (b->p.bridge == DXL_BRIDGE_ARBOTIX) {
        uint8_t params[2 + 32];
        params[0] = (uint8_t)addr;
        params[1] = (uint8_t)len;
        memcpy(params + 2, ids, (size_t)n);
        mv_status s = transact(b, encode(b, DXL_ID_BROADCAST, DXL_INST_ARB_SYNC_READ, params, 2 + (size_t)n),
                               DXL_ID_BROADCAST, "ArbotiX-M combined read");
        if (s != MV_OK)
            return s;
        if (b->reply.n_params != n * len) {
            snprintf(b->fault, sizeof b->fault, "ArbotiX-M combined read: %d bytes back, expected %d",
                     b->reply.n_params, n * len);
            return MV_ERR_DEVICE;
        }
        int missing = -1;
        for (int i = 0; i < n; i++) {
            const uint8_t *d = b->reply.params + (size_t)i * len;
            int ff = 1;
            for (int k = 0; k < len; k++)
                ff &= d[k] == 0xFF;
            /* The firmware sends FF bytes for a servo that did not answer. */
            if (ff) {
                if (missing < 0)
                    missing = ids[i];
                continue;
            }
            memcpy(out + (size_t)i * len, d, len);
            if (answered)
                answered[i] = 1;
        }
        if (missing >= 0) {
            snprintf(b->fault, sizeof b->fault, "ArbotiX-M combined read: ID %d did not answer", missing);
            return MV_ERR_TIMEOUT;
        }
        return MV_OK;
    }
    /* Direct 1.0 has no sync read for these models: read them one by one. */
    mv_status first = MV_OK;
    for (int i = 0; i < n; i++) {
        uint8_t e = 0;
        mv_status s = dxl_bus_read(b, ids[i], addr, len, out + (size_t)i * len, &e);
        if (s == MV_OK) {
            if (answered)
                answered[i] = 1;
            if (errors)
                errors[i] = e;
        } else if (first == MV_OK) {
            first = s;
        }
        if (b->failed)
            return MV_ERR_DEVICE;
    }
    return first;
}
