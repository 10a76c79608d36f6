/* Exercises the C API from C99: load, size an arena, run twice in a static
 * arena, and check the error paths return codes with messages. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "synet/synet_c.h"

#define CHECK(cond)                                             \
  do {                                                          \
    if (!(cond)) {                                              \
      fprintf(stderr, "%s:%d: check failed: %s (last error: %s)\n", __FILE__, __LINE__, #cond, \
              synet_last_error());                              \
      return 1;                                                 \
    }                                                           \
  } while (0)

static _Alignas(64) unsigned char g_arena[64u << 20];

int main(int argc, char** argv) {
  synet_model* model = NULL;
  synet_session* session = NULL;
  size_t need = 0;
  size_t in_bytes = 1 * 3 * 240 * 320 * sizeof(float);
  size_t out_bytes = 1 * 1 * 30 * 40 * sizeof(float);
  float* input;
  float* out1;
  float* out2;
  size_t i;
  if (argc != 2) {
    fprintf(stderr, "usage: c_api_test MODEL.synet\n");
    return 2;
  }
  CHECK(synet_model_load("/nonexistent/model.synet", &model) == SYNET_IO_ERROR);
  CHECK(model == NULL);
  CHECK(strlen(synet_last_error()) > 0);

  CHECK(synet_model_load(argv[1], &model) == SYNET_OK);
  CHECK(synet_model_arena_bytes(model, 0, &need) == SYNET_INVALID_ARGUMENT);
  CHECK(synet_model_arena_bytes(model, 2, &need) == SYNET_OK);
  CHECK(need > 0 && need <= sizeof g_arena);
  CHECK(synet_session_create(model, 2, g_arena, need - 64, &session) == SYNET_ARENA_TOO_SMALL);
  CHECK(synet_session_create(model, 2, g_arena, need, &session) == SYNET_OK);

  input = (float*)malloc(in_bytes);
  out1 = (float*)malloc(out_bytes);
  out2 = (float*)malloc(out_bytes);
  for (i = 0; i < in_bytes / sizeof(float); ++i) input[i] = (float)(i % 255) / 255.0f;
  CHECK(synet_session_set_input(session, "nope", input, in_bytes) == SYNET_INVALID_ARGUMENT);
  CHECK(synet_session_set_input(session, "image", input, in_bytes - 4) == SYNET_INVALID_ARGUMENT);
  CHECK(synet_session_set_input(session, "image", input, in_bytes) == SYNET_OK);
  CHECK(synet_session_run(session) == SYNET_OK);
  CHECK(synet_session_get_output(session, "score", out1, out_bytes) == SYNET_OK);
  CHECK(synet_session_run(session) == SYNET_OK);
  CHECK(synet_session_get_output(session, "score", out2, out_bytes) == SYNET_OK);
  for (i = 0; i < out_bytes / sizeof(float); ++i) {
    CHECK(isfinite(out1[i]));
    CHECK(out1[i] >= -1.0001f && out1[i] <= 1.0001f); /* a cosine score */
  }
  CHECK(memcmp(out1, out2, out_bytes) == 0);
  printf("C API: arena %zu bytes, score[0] = %f\n", need, (double)out1[0]);
  free(input);
  free(out1);
  free(out2);
  synet_session_free(session);
  synet_model_free(model);
  return 0;
}
