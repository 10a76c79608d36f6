/* Controller-side decoder of the SyNeT bridge protocol: portable C99, no
 * heap, no OS calls, no libc beyond memcpy/memset. Everything lives in one
 * caller-owned sbd_decoder (4.3 KiB on x86-64 with the default grid size).
 *
 * Use:
 *   sbd_config cfg; sbd_config_default(&cfg);   // times in ms by default
 *   cfg.heartbeat_timeout = 150;                 // in the caller's units
 *   sbd_decoder dec; sbd_init(&dec, &cfg);
 *   on every received frame:  sbd_on_frame(&dec, id, data, len, now);
 *   on every control cycle:   sbd_decision d = sbd_poll(&dec, now);
 *                             if (d.stop) brake();
 *
 * Time: `now` is a monotonic clock in any unit (ms, us, ticks) as a uint32_t
 * that may wrap; only differences are used. Call sbd_poll at least once per
 * heartbeat timeout and more often than every 2^31 units.
 *
 * The decision is STOP unless ALL of these hold (fail-safe by default):
 *  - a valid heartbeat arrived within heartbeat_timeout, and since the last
 *    heartbeat fault (timeout, invalid frame, state other than OK) at least
 *    recover_heartbeats consecutive valid OK heartbeats have arrived (this
 *    also applies at start-up);
 *  - the last heartbeat's state is SBP_STATE_OK;
 *  - a valid command arrived (within command_timeout, when that is not 0)
 *    and it is GO, and no command frame has failed its checks since.
 * A frame on the heartbeat or command ID that fails a check (length, CRC,
 * counter, field range) counts as a fault: a corrupted command is presumed
 * to have been a STOP. Grid frames never change the decision.
 *
 * Not thread-safe: feed one decoder from one context (or lock around it).
 */
#ifndef SYNET_SBD_DECODER_H_
#define SYNET_SBD_DECODER_H_

#include <stddef.h>
#include <stdint.h>

#include "sbd_counter.h"
#include "sbd_grid.h"
#include "sbd_result.h"
#include "sbp_protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sbd_config {
  uint32_t heartbeat_timeout; /* > 0: longest accepted gap between valid heartbeats */
  uint32_t command_timeout;   /* longest gap between valid commands; 0 = not monitored */
  uint8_t max_counter_delta;  /* 1..127: counter step accepted (max_delta - 1 lost frames) */
  uint8_t recover_heartbeats; /* >= 1: consecutive good heartbeats before GO again */
} sbd_config;

/* Defaults in milliseconds: heartbeat 150 (3 periods of a 20 Hz heartbeat),
 * command 300, counter delta 3, recover 3. */
void sbd_config_default(sbd_config* cfg);

/* Why the decision is STOP (bits of sbd_decision.why). */
#define SBD_WHY_NO_HEARTBEAT 0x0001u      /* none received yet */
#define SBD_WHY_HEARTBEAT_TIMEOUT 0x0002u /* none within heartbeat_timeout */
#define SBD_WHY_HEARTBEAT_INVALID 0x0004u /* a heartbeat frame failed its checks */
#define SBD_WHY_RUNTIME_STATE 0x0008u     /* the heartbeat's state is not OK */
#define SBD_WHY_RECOVERING 0x0010u        /* fewer than recover_heartbeats good ones since a fault */
#define SBD_WHY_NO_COMMAND 0x0020u        /* no command received yet */
#define SBD_WHY_COMMAND_STOP 0x0040u      /* the runtime commands STOP */
#define SBD_WHY_COMMAND_TIMEOUT 0x0080u   /* no command within command_timeout */
#define SBD_WHY_COMMAND_INVALID 0x0100u   /* a command frame failed its checks */
#define SBD_WHY_COUNT 9u

/* Name of one SBD_WHY_* bit ("heartbeat-timeout"); "?" for anything else. */
const char* sbd_why_name(uint16_t bit);

typedef struct sbd_decision {
  uint8_t stop;        /* 1 = STOP demanded */
  uint8_t changed;     /* stop or why differs from the previous sbd_poll */
  uint16_t why;        /* SBD_WHY_* bits; 0 exactly when stop == 0 */
  uint32_t since;      /* time of the poll that entered the current decision */
  uint32_t cause_time; /* STOP after GO: time of the evidence behind it (the
                          frame that caused it; for a timeout, the last valid
                          heartbeat/command). The decision latency is since - cause_time. */
} sbd_decision;

typedef struct sbd_heartbeat {
  uint8_t state;      /* SBP_STATE_* */
  uint8_t can_faults; /* SBP_CANFAULT_* (the state byte's high nibble, in place) */
  uint8_t faults;     /* SBP_FAULT_* */
  uint8_t frame;      /* frames processed, mod 256 */
  uint8_t latency_ms;
  uint8_t deadline_misses; /* mod 256 */
  uint8_t model_id;
} sbd_heartbeat;

typedef struct sbd_command {
  uint8_t command; /* SBP_COMMAND_* */
  uint8_t reasons; /* SBP_STOP_* */
  uint16_t source_frame;
  uint8_t obstacle_dm; /* 0.1 m; SBP_OBSTACLE_NONE */
} sbd_command;

typedef struct sbd_stats {
  uint32_t frames;                    /* frames handed to sbd_on_frame */
  uint32_t results[SBD_RESULT_COUNT]; /* ... by result */
  uint32_t heartbeats, commands;      /* valid ones */
  uint32_t grids_completed, grids_dropped;
  uint32_t stops; /* GO -> STOP transitions */
} sbd_stats;

typedef struct sbd_decoder {
  sbd_config cfg;
  sbd_counter ctr_command, ctr_heartbeat, ctr_grid_header, ctr_grid_data, ctr_grid_data_fd;
  /* heartbeat supervision */
  uint8_t hb_seen, hb_timed_out, hb_invalid, hb_bad_state, hb_good_streak;
  uint32_t hb_last, hb_invalid_at, hb_state_at, hb_fault_at;
  sbd_heartbeat hb;
  /* command supervision */
  uint8_t cmd_seen, cmd_timed_out, cmd_invalid, cmd_stop;
  uint32_t cmd_last, cmd_invalid_at, cmd_stop_at;
  sbd_command cmd;
  /* decision */
  uint8_t polled;
  sbd_decision decision;
  sbd_grid_assembler grid;
  sbd_stats stats;
} sbd_decoder;

/* Returns 0, or -1 (decoder left unusable) when cfg is out of range. */
int sbd_init(sbd_decoder* dec, const sbd_config* cfg);

/* One received frame. `can_id` as SocketCAN reports it: an 11-bit ID, with
 * bit 31 (extended), 30 (RTR) or 29 (error) set making it unknown.
 * `data` may be NULL when len is 0. */
sbd_result sbd_on_frame(sbd_decoder* dec, uint32_t can_id, const uint8_t* data, size_t len, uint32_t now);

/* Evaluates timeouts and returns the current decision. */
sbd_decision sbd_poll(sbd_decoder* dec, uint32_t now);

/* Last valid heartbeat / command (NULL before the first), last complete grid. */
const sbd_heartbeat* sbd_last_heartbeat(const sbd_decoder* dec);
const sbd_command* sbd_last_command(const sbd_decoder* dec);
const sbd_grid* sbd_last_grid(const sbd_decoder* dec);
const sbd_stats* sbd_get_stats(const sbd_decoder* dec);

#ifdef __cplusplus
}
#endif

#endif /* SYNET_SBD_DECODER_H_ */
