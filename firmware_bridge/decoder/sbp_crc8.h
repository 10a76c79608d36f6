/* CRC-8 SAE J1850 and the message protection used by every bridge frame.
 *
 * CRC-8 SAE J1850 as in AUTOSAR's CRC library (Crc_CalculateCRC8) and E2E
 * profile 1: width 8, polynomial 0x1D (x^8+x^4+x^3+x^2+1), initial value
 * 0xFF, final XOR 0xFF, no reflection. Check value: "123456789" -> 0x4B.
 *
 * A message's CRC (byte 0) covers, in this order: the data ID (the 11-bit
 * CAN identifier as two bytes, low byte first), then bytes 1..len-1 of the
 * payload. Folding the ID in (like E2E profile 1's data ID) catches a frame
 * whose identifier was corrupted into another valid bridge ID.
 *
 * Pure functions, no state, no libc.
 */
#ifndef SYNET_SBP_CRC8_H_
#define SYNET_SBP_CRC8_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Continues a CRC: pass SBP_CRC8_INIT first, apply SBP_CRC8_XOROUT at the end. */
#define SBP_CRC8_INIT 0xFFu
#define SBP_CRC8_XOROUT 0xFFu
uint8_t sbp_crc8_update(uint8_t reg, const uint8_t* data, size_t len);

/* The plain CRC-8 SAE J1850 of a buffer (init and final XOR applied). */
uint8_t sbp_crc8(const uint8_t* data, size_t len);

/* The CRC byte of a message with identifier `can_id` and payload `data[0..len)`
 * (byte 0, the CRC slot itself, is not covered). len must be >= 1. */
uint8_t sbp_message_crc(uint32_t can_id, const uint8_t* data, size_t len);

/* Writes the counter into byte 1 and then the CRC into byte 0. len >= 2. */
void sbp_seal(uint32_t can_id, uint8_t* data, size_t len, uint8_t counter);

#ifdef __cplusplus
}
#endif

#endif /* SYNET_SBP_CRC8_H_ */
