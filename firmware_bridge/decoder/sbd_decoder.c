/* Frame checks (length, CRC, counter, fields) and the heartbeat / command
 * supervision behind the STOP decision. See sbd_decoder.h for the rules. */
#include "sbd_decoder.h"

#include <string.h>

#include "sbp_crc8.h"

#define SBD_ID_FLAGS 0xE0000000u /* SocketCAN: extended, RTR, error */
#define SBD_MAX_INTERVAL 0x7FFFFFFFu

void sbd_config_default(sbd_config* cfg) {
  cfg->heartbeat_timeout = 150;
  cfg->command_timeout = 300;
  cfg->max_counter_delta = 3;
  cfg->recover_heartbeats = 3;
}

const char* sbd_result_name(sbd_result r) {
  switch (r) {
    case SBD_ACCEPTED: return "accepted";
    case SBD_GRID_COMPLETE: return "grid-complete";
    case SBD_REJECT_UNKNOWN_ID: return "unknown-id";
    case SBD_REJECT_LENGTH: return "length";
    case SBD_REJECT_CRC: return "crc";
    case SBD_REJECT_COUNTER_REPEAT: return "counter-repeat";
    case SBD_REJECT_COUNTER_STALE: return "counter-stale";
    case SBD_REJECT_FIELD: return "field";
    case SBD_REJECT_GRID_SEQUENCE: return "grid-sequence";
    case SBD_RESULT_COUNT: break;
  }
  return "?";
}

const char* sbd_why_name(uint16_t bit) {
  switch (bit) {
    case SBD_WHY_NO_HEARTBEAT: return "no-heartbeat";
    case SBD_WHY_HEARTBEAT_TIMEOUT: return "heartbeat-timeout";
    case SBD_WHY_HEARTBEAT_INVALID: return "heartbeat-invalid";
    case SBD_WHY_RUNTIME_STATE: return "runtime-state";
    case SBD_WHY_RECOVERING: return "recovering";
    case SBD_WHY_NO_COMMAND: return "no-command";
    case SBD_WHY_COMMAND_STOP: return "command-stop";
    case SBD_WHY_COMMAND_TIMEOUT: return "command-timeout";
    case SBD_WHY_COMMAND_INVALID: return "command-invalid";
    default: break;
  }
  return "?";
}

int sbd_init(sbd_decoder* dec, const sbd_config* cfg) {
  memset(dec, 0, sizeof *dec);
  sbd_grid_init(&dec->grid);
  dec->decision.stop = 1;
  dec->decision.why = SBD_WHY_NO_HEARTBEAT | SBD_WHY_NO_COMMAND;
  if (cfg == 0 || cfg->heartbeat_timeout == 0 || cfg->heartbeat_timeout > SBD_MAX_INTERVAL ||
      cfg->command_timeout > SBD_MAX_INTERVAL || cfg->max_counter_delta == 0 ||
      cfg->max_counter_delta > 127 || cfg->recover_heartbeats == 0)
    return -1; /* cfg stays zero: heartbeat_timeout 0 marks the decoder unusable */
  dec->cfg = *cfg;
  return 0;
}

/* ---- heartbeat ---- */

static void heartbeat_fault(sbd_decoder* dec, uint32_t now) {
  if (!dec->hb_invalid) dec->hb_invalid_at = now;
  dec->hb_invalid = 1;
  dec->hb_good_streak = 0;
  dec->hb_fault_at = now;
}

static sbd_result on_heartbeat(sbd_decoder* dec, const uint8_t* d, uint32_t now) {
  const uint8_t state = (uint8_t)(d[SBP_HB_OFF_STATE] & SBP_STATE_MASK);
  if (state > SBP_STATE_MAX) {
    heartbeat_fault(dec, now);
    return SBD_REJECT_FIELD;
  }
  /* A gap longer than the timeout counts even if no poll saw it. */
  if (dec->hb_seen && (dec->hb_timed_out || (uint32_t)(now - dec->hb_last) > dec->cfg.heartbeat_timeout)) {
    dec->hb_good_streak = 0;
    dec->hb_fault_at = dec->hb_last;
  }
  dec->hb_seen = 1;
  dec->hb_last = now;
  dec->hb_timed_out = 0;
  dec->hb.state = state;
  dec->hb.can_faults = (uint8_t)(d[SBP_HB_OFF_STATE] & SBP_CANFAULT_MASK);
  dec->hb.faults = d[SBP_HB_OFF_FAULTS];
  dec->hb.frame = d[SBP_HB_OFF_FRAME];
  dec->hb.latency_ms = d[SBP_HB_OFF_LATENCY];
  dec->hb.deadline_misses = d[SBP_HB_OFF_MISSES];
  dec->hb.model_id = d[SBP_HB_OFF_MODEL];
  dec->stats.heartbeats++;
  if (state == SBP_STATE_OK) {
    dec->hb_bad_state = 0;
    if (dec->hb_good_streak < 255) dec->hb_good_streak++;
    if (dec->hb_good_streak >= dec->cfg.recover_heartbeats) dec->hb_invalid = 0;
  } else {
    if (!dec->hb_bad_state) dec->hb_state_at = now;
    dec->hb_bad_state = 1;
    dec->hb_good_streak = 0;
    dec->hb_fault_at = now;
  }
  return SBD_ACCEPTED;
}

/* ---- command ---- */

static void command_fault(sbd_decoder* dec, uint32_t now) {
  if (!dec->cmd_invalid) dec->cmd_invalid_at = now;
  dec->cmd_invalid = 1;
}

static sbd_result on_command(sbd_decoder* dec, const uint8_t* d, uint32_t now) {
  const uint8_t command = d[SBP_CMD_OFF_COMMAND];
  if (command != SBP_COMMAND_GO && command != SBP_COMMAND_STOP) {
    command_fault(dec, now);
    return SBD_REJECT_FIELD;
  }
  dec->cmd_seen = 1;
  dec->cmd_last = now;
  dec->cmd_timed_out = 0;
  dec->cmd_invalid = 0;
  if (command == SBP_COMMAND_STOP && !dec->cmd_stop) dec->cmd_stop_at = now;
  dec->cmd_stop = command == SBP_COMMAND_STOP;
  dec->cmd.command = command;
  dec->cmd.reasons = d[SBP_CMD_OFF_REASONS];
  dec->cmd.source_frame = sbp_get_u16(d + SBP_CMD_OFF_SOURCE_FRAME);
  dec->cmd.obstacle_dm = d[SBP_CMD_OFF_OBSTACLE_DM];
  dec->stats.commands++;
  return SBD_ACCEPTED;
}

/* ---- frames ---- */

static sbd_result check_frame(sbd_decoder* dec, uint32_t id, const uint8_t* data, size_t len, uint32_t now) {
  sbd_counter* ctr;
  size_t want;
  sbd_result r;

  if (dec->cfg.heartbeat_timeout == 0 || (id & SBD_ID_FLAGS) != 0) return SBD_REJECT_UNKNOWN_ID;
  switch (id) {
    case SBP_ID_COMMAND: ctr = &dec->ctr_command; want = SBP_LEN_COMMAND; break;
    case SBP_ID_HEARTBEAT: ctr = &dec->ctr_heartbeat; want = SBP_LEN_HEARTBEAT; break;
    case SBP_ID_GRID_HEADER: ctr = &dec->ctr_grid_header; want = SBP_LEN_GRID_HEADER; break;
    case SBP_ID_GRID_DATA: ctr = &dec->ctr_grid_data; want = SBP_LEN_GRID_DATA; break;
    case SBP_ID_GRID_DATA_FD: ctr = &dec->ctr_grid_data_fd; want = SBP_LEN_GRID_DATA_FD; break;
    default: return SBD_REJECT_UNKNOWN_ID;
  }
  if (len != want || data == 0) {
    r = SBD_REJECT_LENGTH;
  } else if (sbp_message_crc(id, data, len) != data[SBP_OFF_CRC]) {
    r = SBD_REJECT_CRC;
  } else {
    r = sbd_counter_check(ctr, data[SBP_OFF_COUNTER], dec->cfg.max_counter_delta);
  }
  if (r != SBD_ACCEPTED) {
    if (id == SBP_ID_COMMAND) command_fault(dec, now);
    if (id == SBP_ID_HEARTBEAT) heartbeat_fault(dec, now);
    return r;
  }
  switch (id) {
    case SBP_ID_COMMAND: return on_command(dec, data, now);
    case SBP_ID_HEARTBEAT: return on_heartbeat(dec, data, now);
    case SBP_ID_GRID_HEADER: return sbd_grid_on_header(&dec->grid, data, now);
    case SBP_ID_GRID_DATA: return sbd_grid_on_data(&dec->grid, SBP_GRID_LAYOUT_CLASSIC, data, now);
    default: return sbd_grid_on_data(&dec->grid, SBP_GRID_LAYOUT_FD, data, now);
  }
}

sbd_result sbd_on_frame(sbd_decoder* dec, uint32_t can_id, const uint8_t* data, size_t len, uint32_t now) {
  const sbd_result r = check_frame(dec, can_id, data, len, now);
  dec->stats.frames++;
  dec->stats.results[r]++;
  dec->stats.grids_completed = dec->grid.completed;
  dec->stats.grids_dropped = dec->grid.dropped;
  return r;
}

/* ---- decision ---- */

typedef struct why_acc {
  uint16_t why;
  uint32_t cause;
  uint32_t oldest_age;
} why_acc;

/* Adds a reason; the cause of a combined STOP is its oldest evidence. */
static void add_why(why_acc* acc, uint16_t bit, uint32_t event_time, uint32_t now) {
  const uint32_t age = (uint32_t)(now - event_time);
  if (acc->why == 0 || age > acc->oldest_age) {
    acc->oldest_age = age;
    acc->cause = event_time;
  }
  acc->why = (uint16_t)(acc->why | bit);
}

sbd_decision sbd_poll(sbd_decoder* dec, uint32_t now) {
  const sbd_config* cfg = &dec->cfg;
  why_acc acc;
  sbd_decision d;
  const sbd_decision prev = dec->decision;

  acc.why = 0;
  acc.cause = now;
  acc.oldest_age = 0;
  if (cfg->heartbeat_timeout == 0 || !dec->hb_seen) {
    add_why(&acc, SBD_WHY_NO_HEARTBEAT, now, now);
  } else {
    if (dec->hb_timed_out || (uint32_t)(now - dec->hb_last) > cfg->heartbeat_timeout) {
      dec->hb_timed_out = 1; /* latched: stays timed out however far the clock runs */
      add_why(&acc, SBD_WHY_HEARTBEAT_TIMEOUT, dec->hb_last, now);
    }
    if (dec->hb_invalid) add_why(&acc, SBD_WHY_HEARTBEAT_INVALID, dec->hb_invalid_at, now);
    if (dec->hb_bad_state) add_why(&acc, SBD_WHY_RUNTIME_STATE, dec->hb_state_at, now);
    if (acc.why == 0 && dec->hb_good_streak < cfg->recover_heartbeats)
      add_why(&acc, SBD_WHY_RECOVERING, dec->hb_fault_at, now);
  }
  if (!dec->cmd_seen) {
    add_why(&acc, SBD_WHY_NO_COMMAND, now, now);
  } else {
    if (dec->cmd_stop) add_why(&acc, SBD_WHY_COMMAND_STOP, dec->cmd_stop_at, now);
    if (cfg->command_timeout != 0 &&
        (dec->cmd_timed_out || (uint32_t)(now - dec->cmd_last) > cfg->command_timeout)) {
      dec->cmd_timed_out = 1;
      add_why(&acc, SBD_WHY_COMMAND_TIMEOUT, dec->cmd_last, now);
    }
  }
  /* A corrupted command frame may have been a STOP (also before any valid one). */
  if (dec->cmd_invalid) add_why(&acc, SBD_WHY_COMMAND_INVALID, dec->cmd_invalid_at, now);

  d.stop = acc.why != 0;
  d.why = acc.why;
  d.changed = (uint8_t)(!dec->polled || d.stop != prev.stop || d.why != prev.why);
  if (!dec->polled || d.stop != prev.stop) {
    d.since = now;
    d.cause_time = d.stop ? acc.cause : now;
    if (d.stop && dec->polled) dec->stats.stops++;
  } else {
    d.since = prev.since;
    d.cause_time = prev.cause_time;
  }
  dec->polled = 1;
  dec->decision = d;
  return d;
}

const sbd_heartbeat* sbd_last_heartbeat(const sbd_decoder* dec) { return dec->hb_seen ? &dec->hb : 0; }
const sbd_command* sbd_last_command(const sbd_decoder* dec) { return dec->cmd_seen ? &dec->cmd : 0; }
const sbd_grid* sbd_last_grid(const sbd_decoder* dec) { return sbd_grid_last(&dec->grid); }
const sbd_stats* sbd_get_stats(const sbd_decoder* dec) { return &dec->stats; }
