/* The emulated Dynamixel bus (see emu_bus.h). Behaviour follows the ROBOTIS
 * e-Manual for the servos and the ArbotiX-M ROS firmware for the bridge:
 * ID 253 is the bridge, broadcasts are passed on, READ/WRITE of 1-2 bytes are
 * forwarded to one servo, WRITE is answered by the bridge itself, PING is not
 * forwarded, 0x84 is its combined read (FF bytes for a servo that is silent). */
#include "emu_bus.h"

#include <stdio.h>
#include <string.h>

#include <libserialport.h>

#include "drivers/dxl_config.h"
#include "drivers/dxl_proto.h"

static struct {
    int protocol;
    emu_bridge bridge;
    emu_servo servos[EMU_MAX_SERVOS];
    int n;
    int drop, corrupt, wrong_id, truncate;
    int short_reads;
    int vanish_after;            /* < 0: never */
    int vanished;
    int echo;
    char port_name[64];
    uint8_t out[8192];           /* queued reply bytes */
    size_t out_head, out_tail;
    emu_goal_fn goal_fn;
    void *goal_ctx;
    emu_packet_fn packet_fn;
    void *packet_ctx;
    emu_stats st;
} E;

static char g_port_token;        /* what sp_get_port_by_name hands out */

void emu_bus_reset(int protocol, emu_bridge bridge)
{
    memset(&E, 0, sizeof E);
    E.protocol = protocol;
    E.bridge = bridge;
    E.vanish_after = -1;
    snprintf(E.port_name, sizeof E.port_name, "/dev/emu0");
}

emu_servo *emu_bus_add(int id, const char *model, uint32_t present_tick)
{
    const dxl_model *m = dxl_model_find(model);
    if (!m || E.n == EMU_MAX_SERVOS)
        return NULL;
    emu_servo *s = &E.servos[E.n++];
    memset(s, 0, sizeof *s);
    s->id = id;
    s->model_number = m->model_number;
    s->protocol = m->protocol;
    s->addr_goal = m->addr_goal;
    s->goal_len = m->goal_len;
    s->addr_present = m->addr_present;
    s->present_len = m->present_len;
    s->addr_torque = m->addr_torque;
    s->follow = 1;
    dxl_put_le(s->table, (uint32_t)m->model_number, 2);
    s->table[m->protocol == 1 ? 3 : 7] = (uint8_t)id;
    dxl_put_le(s->table + m->addr_present, present_tick, m->present_len);
    dxl_put_le(s->table + m->addr_goal, present_tick, m->goal_len);
    s->table[m->addr_voltage] = 120; /* 12.0 V */
    s->table[m->addr_temp] = 35;
    return s;
}

emu_servo *emu_bus_servo(int id)
{
    for (int i = 0; i < E.n; i++)
        if (E.servos[i].id == id)
            return &E.servos[i];
    return NULL;
}

void emu_bus_drop_replies(int count) { E.drop = count; }
void emu_bus_corrupt_replies(int count) { E.corrupt = count; }
void emu_bus_wrong_id_replies(int count) { E.wrong_id = count; }
void emu_bus_truncate_replies(int count) { E.truncate = count; }
void emu_bus_short_reads(int n) { E.short_reads = n; }
void emu_bus_vanish_after(int writes) { E.vanish_after = writes; }
void emu_bus_echo(int on) { E.echo = on; }

/* Bus Watchdog, address 98 of the X series (1 byte, units of 20 ms, 0 off,
 * -1 once fired): e-Manual, XM430-W350 control table, "Bus Watchdog(98)". */
#define EMU_BUS_WATCHDOG 98

void emu_bus_watchdog_expire(void)
{
    for (int i = 0; i < E.n; i++) {
        emu_servo *s = &E.servos[i];
        if (s->protocol == 2 && s->table[EMU_BUS_WATCHDOG] > 0 && s->table[EMU_BUS_WATCHDOG] <= 127) {
            s->table[EMU_BUS_WATCHDOG] = 0xFF;
            s->watchdog_tripped = 1;
        }
    }
}

void emu_bus_set_port_name(const char *name) { snprintf(E.port_name, sizeof E.port_name, "%s", name); }
void emu_bus_on_goal(emu_goal_fn fn, void *ctx)
{
    E.goal_fn = fn;
    E.goal_ctx = ctx;
}
void emu_bus_on_packet(emu_packet_fn fn, void *ctx)
{
    E.packet_fn = fn;
    E.packet_ctx = ctx;
}
emu_stats emu_bus_stats(void) { return E.st; }

/* ---- replies ---- */
static int take(int *counter)
{
    if (*counter == 0)
        return 0;
    if (*counter > 0)
        (*counter)--;
    return 1;
}

static void queue(const uint8_t *p, size_t n)
{
    if (E.out_tail + n > sizeof E.out) { /* compact */
        memmove(E.out, E.out + E.out_head, E.out_tail - E.out_head);
        E.out_tail -= E.out_head;
        E.out_head = 0;
    }
    if (E.out_tail + n <= sizeof E.out) {
        memcpy(E.out + E.out_tail, p, n);
        E.out_tail += n;
    }
}

static void reply(int id, uint8_t error, const uint8_t *params, size_t n)
{
    if (take(&E.drop))
        return;
    uint8_t pkt[DXL_MAX_PACKET];
    int wrong = take(&E.wrong_id);
    int rid = wrong ? id + 1 : id;
    size_t k = E.protocol == 1 ? 0 : dxl2_encode_status(pkt, sizeof pkt, (uint8_t)rid, error, params, n);
    if (E.protocol == 1) {
        /* 1.0 status: the error byte sits where an instruction would. */
        k = dxl1_encode(pkt, sizeof pkt, (uint8_t)rid, error, params, n);
    }
    if (k == 0)
        return;
    if (take(&E.corrupt))
        pkt[k - 1] ^= 0x5A;
    if (take(&E.truncate))
        k /= 2; /* the line went quiet mid-packet: the rest never comes */
    queue(pkt, k);
    E.st.replies++;
}

static void set_goal(emu_servo *s, uint16_t addr, const uint8_t *data, uint16_t len)
{
    if (s->protocol == 2 && addr <= EMU_BUS_WATCHDOG && addr + len > EMU_BUS_WATCHDOG) {
        /* Writing 0 clears a fired watchdog; a period (re)arms it. */
        uint8_t v = data[EMU_BUS_WATCHDOG - addr];
        if (v == 0)
            s->watchdog_tripped = 0;
    }
    if (s->watchdog_tripped && addr <= s->addr_goal + s->goal_len && addr + len > s->addr_goal) {
        /* A fired watchdog makes the goal registers read-only. */
        E.st.refused_goals++;
        return;
    }
    memcpy(s->table + addr, data, len);
    if (addr <= s->addr_goal && addr + len >= s->addr_goal + s->goal_len) {
        uint32_t g = dxl_get_le(s->table + s->addr_goal, s->goal_len);
        if (s->follow)
            dxl_put_le(s->table + s->addr_present, g, s->present_len);
        if (E.goal_fn)
            E.goal_fn(E.goal_ctx, s->id, g);
    }
}

/* A servo's own handling of an instruction addressed to it. */
static void servo_handle(emu_servo *s, const dxl_packet *p)
{
    int p1 = E.protocol == 1;
    if (s->silent)
        return;
    switch (p->inst) {
    case DXL_INST_PING:
        E.st.pings++;
        if (p1) {
            reply(s->id, s->error, NULL, 0);
        } else {
            uint8_t d[3] = {(uint8_t)s->model_number, (uint8_t)(s->model_number >> 8), 45};
            reply(s->id, s->error, d, 3);
        }
        break;
    case DXL_INST_READ: {
        E.st.reads++;
        size_t a = p1 ? 1 : 2;
        if (p->n_params != 2 * a)
            return;
        uint32_t addr = dxl_get_le(p->params, (int)a), len = dxl_get_le(p->params + a, (int)a);
        if (addr + len > sizeof s->table)
            return;
        reply(s->id, s->error, s->table + addr, len);
        break;
    }
    case DXL_INST_WRITE: {
        E.st.writes++;
        size_t a = p1 ? 1 : 2;
        if (p->n_params <= a)
            return;
        uint32_t addr = dxl_get_le(p->params, (int)a);
        uint16_t len = (uint16_t)(p->n_params - a);
        if (addr + len > sizeof s->table)
            return;
        set_goal(s, (uint16_t)addr, p->params + a, len);
        reply(s->id, s->error, NULL, 0);
        break;
    }
    case DXL_INST_REBOOT:
        if (p1)
            return; /* 1.0 has no such instruction: no answer */
        E.st.reboots++;
        s->reboots++;
        reply(s->id, 0, NULL, 0);
        /* Restarted: the error cleared, the RAM area (torque, watchdog) reset. */
        s->error = 0;
        s->watchdog_tripped = 0;
        s->table[s->addr_torque] = 0;
        s->table[EMU_BUS_WATCHDOG] = 0;
        break;
    default:
        break;
    }
}

static void sync_write(const dxl_packet *p)
{
    E.st.sync_writes++;
    size_t a = E.protocol == 1 ? 1 : 2;
    if (p->n_params < 2 * a)
        return;
    uint16_t addr = (uint16_t)dxl_get_le(p->params, (int)a), len = (uint16_t)dxl_get_le(p->params + a, (int)a);
    E.st.last_sync_addr = addr;
    E.st.last_sync_len = len;
    for (size_t k = 2 * a; k + 1 + len <= p->n_params; k += 1u + len) {
        emu_servo *s = emu_bus_servo(p->params[k]);
        if (s && !s->silent && addr + len <= sizeof s->table)
            set_goal(s, addr, p->params + k + 1, len);
    }
}

static void handle_direct(const dxl_packet *p)
{
    if (p->id == DXL_ID_BROADCAST) {
        if (p->inst == DXL_INST_SYNC_WRITE) {
            sync_write(p);
        } else if (p->inst == DXL_INST_SYNC_READ && E.protocol == 2 && p->n_params >= 4) {
            E.st.sync_reads++;
            uint16_t addr = (uint16_t)dxl_get_le(p->params, 2), len = (uint16_t)dxl_get_le(p->params + 2, 2);
            for (size_t k = 4; k < p->n_params; k++) {
                emu_servo *s = emu_bus_servo(p->params[k]);
                if (s && !s->silent && addr + len <= sizeof s->table)
                    reply(s->id, s->error, s->table + addr, len);
            }
        }
        return;
    }
    emu_servo *s = emu_bus_servo(p->id);
    if (s)
        servo_handle(s, p);
}

static void handle_arbotix(const dxl_packet *p)
{
    if (p->id == DXL_ID_ARBOTIX) {
        /* The bridge's own register table: model number 0, version 1. */
        if (p->inst == DXL_INST_PING || p->inst == DXL_INST_WRITE)
            reply(DXL_ID_ARBOTIX, 0, NULL, 0);
        else if (p->inst == DXL_INST_READ && p->n_params == 2) {
            uint8_t regs[64] = {0, 0, 1, DXL_ID_ARBOTIX};
            if (p->params[0] + p->params[1] <= 64)
                reply(DXL_ID_ARBOTIX, 0, regs + p->params[0], p->params[1]);
        }
        return;
    }
    if (p->id == DXL_ID_BROADCAST) {
        if (p->inst == DXL_INST_ARB_SYNC_READ && p->n_params >= 2) {
            E.st.arb_reads++;
            uint8_t addr = p->params[0], len = p->params[1];
            uint8_t data[256];
            size_t n = 0;
            for (size_t k = 2; k < p->n_params && n + len <= sizeof data; k++) {
                emu_servo *s = emu_bus_servo(p->params[k]);
                if (s && !s->silent)
                    memcpy(data + n, s->table + addr, len);
                else
                    memset(data + n, 0xFF, len);
                n += len;
            }
            reply(DXL_ID_BROADCAST, 0, data, n);
        } else if (p->inst == DXL_INST_SYNC_WRITE) {
            sync_write(p); /* passed through, no reply */
        }
        return;
    }
    emu_servo *s = emu_bus_servo(p->id);
    if (p->inst == DXL_INST_READ && p->n_params == 2 && p->params[1] <= 2) {
        E.st.reads++;
        if (s && !s->silent) /* the servo's own status packet, passed back */
            reply(s->id, s->error, s->table + p->params[0], p->params[1]);
    } else if (p->inst == DXL_INST_WRITE && (p->n_params == 2 || p->n_params == 3)) {
        E.st.writes++;
        if (s && !s->silent)
            set_goal(s, p->params[0], p->params + 1, (uint16_t)(p->n_params - 1));
        reply(p->id, 0, NULL, 0); /* the bridge answers, error 0, servo or not */
    }
}

/* ---- the wrapped libserialport calls ---- */
enum sp_return __wrap_sp_get_port_by_name(const char *portname, struct sp_port **port_ptr)
{
    if (!portname || strcmp(portname, E.port_name) != 0)
        return SP_ERR_ARG;
    *port_ptr = (struct sp_port *)&g_port_token;
    return SP_OK;
}

void __wrap_sp_free_port(struct sp_port *port) { (void)port; }

enum sp_return __wrap_sp_open(struct sp_port *port, enum sp_mode flags)
{
    (void)flags;
    if (port != (struct sp_port *)&g_port_token || E.vanished)
        return SP_ERR_FAIL;
    E.st.opens++;
    E.st.open = 1;
    E.out_head = E.out_tail = 0;
    return SP_OK;
}

enum sp_return __wrap_sp_close(struct sp_port *port)
{
    (void)port;
    E.st.closes++;
    E.st.open = 0;
    return SP_OK;
}

enum sp_return __wrap_sp_set_baudrate(struct sp_port *port, int baudrate) { (void)port; (void)baudrate; return E.vanished ? SP_ERR_FAIL : SP_OK; }
enum sp_return __wrap_sp_set_bits(struct sp_port *port, int bits) { (void)port; (void)bits; return SP_OK; }
enum sp_return __wrap_sp_set_parity(struct sp_port *port, enum sp_parity parity) { (void)port; (void)parity; return SP_OK; }
enum sp_return __wrap_sp_set_stopbits(struct sp_port *port, int stopbits) { (void)port; (void)stopbits; return SP_OK; }
enum sp_return __wrap_sp_set_flowcontrol(struct sp_port *port, enum sp_flowcontrol fc) { (void)port; (void)fc; return SP_OK; }

enum sp_return __wrap_sp_flush(struct sp_port *port, enum sp_buffer buffers)
{
    (void)port;
    (void)buffers;
    if (E.vanished)
        return SP_ERR_FAIL;
    E.st.flushes++;
    E.out_head = E.out_tail = 0;
    return SP_OK;
}

enum sp_return __wrap_sp_blocking_write(struct sp_port *port, const void *buf, size_t count, unsigned int timeout_ms)
{
    (void)port;
    (void)timeout_ms;
    if (E.vanished || !E.st.open)
        return SP_ERR_FAIL;
    if (E.vanish_after == 0) {
        E.vanished = 1;
        return SP_ERR_FAIL;
    }
    if (E.vanish_after > 0)
        E.vanish_after--;
    const uint8_t *b = buf;
    if (E.echo)
        queue(b, count); /* the line hands our own bytes back before any answer */
    size_t at = 0;
    while (at < count) {
        dxl_packet p;
        size_t used = 0, need = 0;
        dxl_pkt_result r = E.protocol == 1 ? dxl1_decode_instruction(b + at, count - at, &p, &used, &need)
                                           : dxl2_decode(b + at, count - at, &p, &used, &need);
        if (r != DXL_PKT_OK) {
            E.st.bad_packets++;
            break;
        }
        at += used;
        E.st.packets++;
        if (E.bridge == EMU_ARBOTIX)
            handle_arbotix(&p);
        else
            handle_direct(&p);
        if (E.packet_fn)
            E.packet_fn(E.packet_ctx, p.id, p.inst);
    }
    return (enum sp_return)count;
}

enum sp_return __wrap_sp_blocking_read(struct sp_port *port, void *buf, size_t count, unsigned int timeout_ms)
{
    (void)port;
    (void)timeout_ms;
    if (E.vanished || !E.st.open)
        return SP_ERR_FAIL;
    size_t avail = E.out_tail - E.out_head;
    size_t n = count < avail ? count : avail;
    if (E.short_reads > 0 && n > (size_t)E.short_reads)
        n = (size_t)E.short_reads;
    memcpy(buf, E.out + E.out_head, n);
    E.out_head += n;
    return (enum sp_return)n;
}
