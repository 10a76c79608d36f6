// The depthwise 3x3 INT8 channel body (common/qdepthwise_impl.h) built
// with the neon set's flags, so its tap loops vectorise to that width.
#include "common/qdepthwise.h"
#include "common/qdepthwise_impl.h"

namespace synet {

QdwChannelFn qdepthwise_channel_neon() { return qdw_channel; }

}  // namespace synet
