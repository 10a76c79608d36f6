/* SyNeT-RT C API, for firmware-adjacent code that cannot use C++.
 *
 * Every function returns SYNET_OK (0) or an error code; the message of the
 * last error on the calling thread is available from synet_last_error().
 * Handles are opaque. A model may be shared by several sessions; free the
 * sessions before the model. No function here allocates during
 * synet_session_run().
 */
#ifndef SYNET_SYNET_C_H_
#define SYNET_SYNET_C_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum synet_status {
  SYNET_OK = 0,
  SYNET_INVALID_ARGUMENT = 1,
  SYNET_INVALID_MODEL = 2,
  SYNET_UNSUPPORTED = 3,
  SYNET_ARENA_TOO_SMALL = 4,
  SYNET_UNSUPPORTED_HARDWARE = 5,
  SYNET_IO_ERROR = 6,
  SYNET_RUNTIME_ERROR = 7,
  SYNET_INTERNAL = 8
} synet_status;

typedef struct synet_model synet_model;
typedef struct synet_session synet_session;

/* Message of the last failed call on this thread ("" if none). Valid until
 * the next failing call on the same thread. */
const char* synet_last_error(void);

synet_status synet_model_load(const char* path, synet_model** out_model);
/* `bytes` must be 64-byte aligned and outlive the model (no copy). */
synet_status synet_model_from_buffer(const void* bytes, size_t size, synet_model** out_model);
void synet_model_free(synet_model* model);
/* Arena bytes a session of this model with `num_threads` threads needs (for a
 * static buffer): kernels plan scratch per thread. */
synet_status synet_model_arena_bytes(const synet_model* model, int num_threads, size_t* out_bytes);

/* `arena` may be NULL (the session allocates it once) or a 64-byte aligned
 * caller buffer of at least synet_model_arena_bytes(model, num_threads) bytes. */
synet_status synet_session_create(const synet_model* model, int num_threads, void* arena,
                                  size_t arena_bytes, synet_session** out_session);
void synet_session_free(synet_session* session);

/* Copies `nbytes` (must equal the tensor's size) into / out of the session. */
synet_status synet_session_set_input(synet_session* session, const char* name, const void* data,
                                     size_t nbytes);
synet_status synet_session_get_output(const synet_session* session, const char* name, void* data,
                                      size_t nbytes);
synet_status synet_session_run(synet_session* session);

#ifdef __cplusplus
}
#endif

#endif /* SYNET_SYNET_C_H_ */
