#include "sbd_counter.h"

void sbd_counter_reset(sbd_counter* c) {
  c->last = 0;
  c->synced = 0;
}

sbd_result sbd_counter_check(sbd_counter* c, uint8_t value, uint8_t max_delta) {
  uint8_t delta;
  if (!c->synced) {
    c->synced = 1;
    c->last = value;
    return SBD_ACCEPTED;
  }
  delta = (uint8_t)(value - c->last); /* modulo 256 */
  if (delta == 0) return SBD_REJECT_COUNTER_REPEAT;
  c->last = value;
  return delta <= max_delta ? SBD_ACCEPTED : SBD_REJECT_COUNTER_STALE;
}
