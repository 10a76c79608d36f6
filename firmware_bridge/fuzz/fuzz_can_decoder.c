/* libFuzzer target for the C99 decoder: any sequence of frames and clock
 * steps must keep the decoder's promises, never read or write out of bounds
 * (ASan) and never hit undefined behaviour (UBSan).
 *
 * Input: records of
 *   op     bits 0-2: identifier (command, heartbeat, grid header, grid data,
 *                    grid data FD, or an arbitrary 11-bit/flagged ID from the
 *                    next two bytes); bit 3: seal (write a valid CRC, so the
 *                    fuzzer gets past the CRC check); bit 4: poll afterwards;
 *                    bits 5-7: clock step scale
 *   len    payload length (mod 65)
 *   data   len bytes
 *   step   clock advance, scaled by the op's bits 5-7 (up to ~2^31 units)
 * Invariants checked after every poll (trap on violation):
 *   - stop == (why != 0);
 *   - GO only with a recent OK heartbeat, a GO command and no latched fault;
 *   - a complete grid is within bounds and every cell is readable;
 *   - the statistics add up.
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "sbd_decoder.h"
#include "sbp_crc8.h"

static void check(const sbd_decoder* d, sbd_decision dec, uint32_t now) {
  const sbd_stats* s = sbd_get_stats(d);
  uint32_t sum = 0;
  unsigned i;
  if (dec.stop != (dec.why != 0)) __builtin_trap();
  if (!dec.stop) {
    const sbd_heartbeat* hb = sbd_last_heartbeat(d);
    const sbd_command* cmd = sbd_last_command(d);
    if (!hb || hb->state != SBP_STATE_OK) __builtin_trap();
    if ((uint32_t)(now - d->hb_last) > d->cfg.heartbeat_timeout) __builtin_trap();
    if (!cmd || cmd->command != SBP_COMMAND_GO || d->cmd_invalid || d->hb_invalid) __builtin_trap();
    if (d->hb_good_streak < d->cfg.recover_heartbeats) __builtin_trap();
  }
  for (i = 0; i < SBD_RESULT_COUNT; ++i) sum += s->results[i];
  if (sum != s->frames) __builtin_trap();
  {
    const sbd_grid* g = sbd_last_grid(d);
    if (g) {
      unsigned r, c, acc = 0;
      if (g->rows == 0 || g->cols == 0 || (uint32_t)g->rows * g->cols > SBD_GRID_MAX_CELLS) __builtin_trap();
      for (r = 0; r < g->rows; ++r)
        for (c = 0; c < g->cols; ++c) acc += sbd_grid_cell(g, r, c);
      if (acc > 15u * g->rows * g->cols) __builtin_trap();
    }
  }
}

int LLVMFuzzerTestOneInput(const uint8_t* in, size_t size) {
  static const uint32_t kIds[5] = {SBP_ID_COMMAND, SBP_ID_HEARTBEAT, SBP_ID_GRID_HEADER, SBP_ID_GRID_DATA,
                                   SBP_ID_GRID_DATA_FD};
  sbd_config cfg;
  sbd_decoder dec;
  uint32_t now = 0;
  size_t pos = 0;
  uint8_t frame[SBP_MAX_LEN];

  sbd_config_default(&cfg);
  if (size > 0) { /* the first byte varies the configuration a little */
    cfg.max_counter_delta = (uint8_t)(1 + (in[0] & 7));
    cfg.recover_heartbeats = (uint8_t)(1 + ((in[0] >> 3) & 3));
    cfg.command_timeout = (in[0] & 0x20) ? 0 : 300;
    pos = 1;
  }
  if (sbd_init(&dec, &cfg) != 0) __builtin_trap();
  check(&dec, sbd_poll(&dec, now), now);

  while (pos + 2 <= size) {
    const uint8_t op = in[pos];
    size_t len = in[pos + 1] % (SBP_MAX_LEN + 1);
    uint32_t id;
    pos += 2;
    if ((op & 7) < 5) {
      id = kIds[op & 7];
    } else {
      if (pos + 2 > size) break;
      id = (uint32_t)in[pos] | ((uint32_t)in[pos + 1] << 8);
      id = (id & 0x7FFu) | ((uint32_t)(in[pos + 1] & 0xE0u) << 24);
      pos += 2;
    }
    if (len > size - pos) len = size - pos;
    memset(frame, 0, sizeof frame);
    memcpy(frame, in + pos, len);
    pos += len;
    if ((op & 8) && len >= 2) frame[0] = sbp_message_crc(id & 0x7FFu, frame, len);
    if (pos < size) {
      const unsigned scale = (unsigned)(op >> 5) * 4u; /* shift 0..28 */
      now += (uint32_t)in[pos++] << scale;
    }
    sbd_on_frame(&dec, id, len ? frame : NULL, len, now);
    if (op & 0x10) check(&dec, sbd_poll(&dec, now), now);
  }
  check(&dec, sbd_poll(&dec, now), now);
  return 0;
}
