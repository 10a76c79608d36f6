// Flash attention built with this directory's ISA flags (attention_impl.h).
#include "common/attention_impl.h"

namespace synet {

const AttentionUkernel& attention_ukernel_avx512() {
  static const AttentionUkernel k{attention_range, attention_slot_floats, kRows, kKeyChunk, kKeyTile,
                                  "attn_f32_flash_6x64__avx512", attention_finish_rows};
  return k;
}

}  // namespace synet
