/* Outcome of handing one CAN frame to the decoder (sbd_on_frame). */
#ifndef SYNET_SBD_RESULT_H_
#define SYNET_SBD_RESULT_H_

#ifdef __cplusplus
extern "C" {
#endif

typedef enum sbd_result {
  SBD_ACCEPTED = 0,              /* valid; state updated */
  SBD_GRID_COMPLETE = 1,         /* valid, and it completed a grid (sbd_last_grid) */
  SBD_REJECT_UNKNOWN_ID = 2,     /* not a bridge ID (or extended / RTR / error frame) */
  SBD_REJECT_LENGTH = 3,         /* wrong length for the ID */
  SBD_REJECT_CRC = 4,            /* CRC-8 mismatch */
  SBD_REJECT_COUNTER_REPEAT = 5, /* same rolling counter as the previous frame: repeated/replayed */
  SBD_REJECT_COUNTER_STALE = 6,  /* counter not 1..max_counter_delta ahead: stale, out of order or jumped */
  SBD_REJECT_FIELD = 7,          /* a field outside its defined range */
  SBD_REJECT_GRID_SEQUENCE = 8,  /* grid frame that fits no sequence: duplicate, out of range, done */
  SBD_RESULT_COUNT = 9
} sbd_result;

#define SBD_IS_REJECT(r) ((r) >= SBD_REJECT_UNKNOWN_ID)

/* Short lower-case name ("crc", "counter-repeat", ...); never NULL. */
const char* sbd_result_name(sbd_result r);

#ifdef __cplusplus
}
#endif

#endif /* SYNET_SBD_RESULT_H_ */
