// The `synet` subcommands. Each gets the arguments after its name and returns
// the process exit code (0 on success; errors are printed to stderr).
#pragma once

namespace synet::cli {

int cmd_convert(int argc, char** argv);
int cmd_inspect(int argc, char** argv);
int cmd_infer(int argc, char** argv);
int cmd_bench(int argc, char** argv);
int cmd_run(int argc, char** argv);
int cmd_eval(int argc, char** argv);
int cmd_synth(int argc, char** argv);
int cmd_replay(int argc, char** argv);
int cmd_calibrate(int argc, char** argv);

}  // namespace synet::cli
