// `synet`: one program, several subcommands (git-style).
#include <cstdio>
#include <cstring>

#include "commands.h"

namespace {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(int argc, char** argv);
};

constexpr Command kCommands[] = {
    {"convert", "ONNX model -> .synet deploy file (shapes resolved, constants folded, ops fused)",
     synet::cli::cmd_convert},
    {"inspect", "print a model's graph, MACs per op, weight bytes and arena plan", synet::cli::cmd_inspect},
    {"infer", "run a model on .npy inputs and write every output as .npy", synet::cli::cmd_infer},
    {"bench", "time repeated runs of a model (latency distribution)", synet::cli::cmd_bench},
    {"calibrate", "quantize a model to INT8 from representative images; report what it cost", synet::cli::cmd_calibrate},
    {"eval", "AUROC, MaxF, AP, PRE/REC/FPR/FNR and object-centric FPR of models on images + masks",
     synet::cli::cmd_eval},
    {"synth", "paste synthetic negatives (obstacle cutouts) into the ground region of images", synet::cli::cmd_synth},
    {"run", "camera/video/folder -> traversability grid and STOP decision -> CAN", synet::cli::cmd_run},
    {"replay", "print a candump log's commands, heartbeats and grids (decoder-checked); resend it on CAN",
     synet::cli::cmd_replay},
};

void print_usage(std::FILE* f) {
  std::fprintf(f, "usage: synet COMMAND [ARGS...]\n\nSyNeT-RT: traversability models on robot CPUs.\n\ncommands:\n");
  for (const auto& c : kCommands) std::fprintf(f, "  %-10s %s\n", c.name, c.summary);
  std::fprintf(f, "\n'synet COMMAND --help' describes a command.\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    print_usage(stderr);
    return 2;
  }
  if (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "help") == 0) {
    print_usage(stdout);
    return 0;
  }
  for (const auto& c : kCommands)
    if (std::strcmp(argv[1], c.name) == 0) return c.run(argc - 2, argv + 2);
  std::fprintf(stderr, "synet: unknown command '%s'\n\n", argv[1]);
  print_usage(stderr);
  return 2;
}
