/* An emulated Dynamixel bus behind the libserialport calls the driver makes.
 * Test binaries link it with -Wl,--wrap=sp_... so that the driver's sp_*
 * calls land here: instruction packets written are parsed and answered with
 * status packets the way real servos (and optionally an ArbotiX-M bridge)
 * would, with faults injected on demand. No allocation; one bus per process.
 *
 * Reads never block: when no reply is queued, sp_blocking_read returns 0 at
 * once, which the driver takes as its timeout expiring. */
#ifndef MV_TEST_EMU_BUS_H
#define MV_TEST_EMU_BUS_H

#include <stdint.h>

#define EMU_MAX_SERVOS 16

typedef struct {
    int id;
    int model_number;
    int protocol;
    uint16_t addr_goal, goal_len, addr_present, present_len, addr_torque;
    uint8_t table[256];          /* the control table */
    uint8_t error;               /* error byte every status packet carries */
    int follow;                  /* 1: present position jumps to each goal (default) */
    int silent;                  /* 1: never answers */
    int watchdog_tripped;        /* 2.0: the bus watchdog fired; goals are refused until 98 is written 0 */
    unsigned long reboots;
} emu_servo;

typedef enum { EMU_DIRECT = 0, EMU_ARBOTIX = 1 } emu_bridge;

/* Forgets everything: no servos, no faults, counters zero. */
void emu_bus_reset(int protocol, emu_bridge bridge);
/* Adds a servo of a model known to dxl_model_find ("MX-64", ...) at a position. */
emu_servo *emu_bus_add(int id, const char *model, uint32_t present_tick);
emu_servo *emu_bus_servo(int id);

/* Faults, each for the next `count` status packets (count < 0: for ever). */
void emu_bus_drop_replies(int count);        /* no reply */
void emu_bus_corrupt_replies(int count);     /* checksum / CRC byte flipped */
void emu_bus_wrong_id_replies(int count);    /* a valid packet from ID + 1 */
void emu_bus_truncate_replies(int count);    /* only the first half of the packet arrives */
/* Hands out at most n bytes per sp_blocking_read (0: no limit). */
void emu_bus_short_reads(int n);
/* After `writes` more successful sp_blocking_write calls the port fails. */
void emu_bus_vanish_after(int writes);
/* A half-duplex adapter: every byte written comes back first. */
void emu_bus_echo(int on);
/* The bus watchdog of every 2.0 servo that has it armed (address 98 > 0)
 * fires, as after a silence longer than its period: 98 reads -1 (0xFF). */
void emu_bus_watchdog_expire(void);
/* Port names other than this one do not exist (default "/dev/emu0"). */
void emu_bus_set_port_name(const char *name);

/* Called for every goal position a servo takes (WRITE or SYNC_WRITE). */
typedef void (*emu_goal_fn)(void *ctx, int id, uint32_t goal_tick);
void emu_bus_on_goal(emu_goal_fn fn, void *ctx);
/* Called after each packet the driver writes, with its instruction and target ID. */
typedef void (*emu_packet_fn)(void *ctx, int id, int inst);
void emu_bus_on_packet(emu_packet_fn fn, void *ctx);

typedef struct {
    unsigned long packets;       /* instruction packets parsed */
    unsigned long bad_packets;   /* undecodable writes */
    unsigned long sync_writes;
    unsigned long reads, writes, pings, sync_reads, arb_reads, reboots;
    unsigned long refused_goals;  /* goals a tripped watchdog refused */
    unsigned long replies;
    unsigned long opens, closes, flushes;
    int open;                    /* the port is open now */
    uint16_t last_sync_addr, last_sync_len;
} emu_stats;
emu_stats emu_bus_stats(void);

#endif
