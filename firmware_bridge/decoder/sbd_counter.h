/* Rolling-counter check (the "alive counter" of AUTOSAR E2E profile 1, with
 * an 8-bit counter). One tracker per CAN ID.
 *
 * The first frame synchronises. After that a frame is accepted when its
 * counter is 1..max_delta ahead of the previous one (max_delta - 1 frames
 * may have been lost); the same value is a repeat (a duplicated or replayed
 * frame), anything else is stale/out-of-order. A stale frame is rejected,
 * but the tracker adopts its value, so a sender that restarted is followed
 * after one rejection: the caller's state machine (sbd_decoder) still sees
 * the rejection and fails safe. The counter detects repeated, delayed and
 * lost frames from faulty nodes, gateways or buffers; it is not a defence
 * against a deliberate attacker (that would need a MAC, e.g. AUTOSAR SecOC).
 */
#ifndef SYNET_SBD_COUNTER_H_
#define SYNET_SBD_COUNTER_H_

#include <stdint.h>

#include "sbd_result.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sbd_counter {
  uint8_t last;
  uint8_t synced;
} sbd_counter;

void sbd_counter_reset(sbd_counter* c);
/* SBD_ACCEPTED, SBD_REJECT_COUNTER_REPEAT or SBD_REJECT_COUNTER_STALE. */
sbd_result sbd_counter_check(sbd_counter* c, uint8_t value, uint8_t max_delta);

#ifdef __cplusplus
}
#endif

#endif /* SYNET_SBD_COUNTER_H_ */
