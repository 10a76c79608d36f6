#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "cli.h"
#include "commands.h"
#include "model_source.h"
#include "npy.h"
#include "npy_inputs.h"

namespace synet::cli {

namespace {

// Output names can contain characters a file name cannot.
std::string file_name_for(const std::string& tensor_name) {
  std::string s = tensor_name.empty() ? std::string("output") : tensor_name;
  for (char& c : s)
    if (c == '/' || c == '\\' || c == ':' || c == '\0') c = '_';
  if (s == "." || s == "..") s = "_" + s;
  return s + ".npy";
}

bool ensure_dir(const std::string& dir, std::string* err) {
  struct stat st {};
  if (::stat(dir.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) return true;
    *err = "'" + dir + "' exists and is not a directory";
    return false;
  }
  if (::mkdir(dir.c_str(), 0755) != 0) {
    *err = "cannot create directory '" + dir + "': " + std::strerror(errno);
    return false;
  }
  return true;
}

}  // namespace

int cmd_infer(int argc, char** argv) {
  const std::vector<FlagSpec> flags = {
      {"--input", "-i", true, true, "NAME=FILE.npy (or just FILE.npy for a one-input model)"},
      {"--output", "-o", true, false, "directory for the outputs, written as DIR/NAME.npy (required)"},
      {"--threads", "-t", true, false, "worker threads (default 1)"},
      {"--shape", "", true, true, "NAME:1x3x240x320 for an .onnx model with symbolic input dims"},
  };
  ParsedArgs args;
  std::string err;
  if (!parse_args(argc, argv, flags, &args, &err)) {
    std::fprintf(stderr, "synet infer: %s (see --help)\n", err.c_str());
    return 2;
  }
  if (args.has("--help")) {
    std::printf("usage: synet infer MODEL(.synet|.onnx) --input NAME=FILE.npy ... --output DIR\n\n"
                "Runs the model once and writes every output as DIR/NAME.npy, to compare with\n"
                "another framework's numbers.\n\n%s",
                format_flags(flags).c_str());
    return 0;
  }
  if (args.positional.size() != 1 || !args.has("--output")) {
    std::fprintf(stderr, "synet infer: need one MODEL and --output DIR (see --help)\n");
    return 2;
  }
  long long threads = 1;
  if (args.has("--threads") && !parse_int(args.get("--threads"), 1, 256, &threads)) {
    std::fprintf(stderr, "synet infer: --threads must be an integer in [1, 256]\n");
    return 2;
  }
  auto model = load_model_any(args.positional[0], args.all("--shape"));
  if (!model.ok()) {
    std::fprintf(stderr, "synet infer: %s\n", model.status().to_string().c_str());
    return 1;
  }
  SessionOptions opt;
  opt.num_threads = static_cast<int>(threads);
  auto session = Session::create(*model, opt);
  if (!session.ok()) {
    std::fprintf(stderr, "synet infer: %s\n", session.status().to_string().c_str());
    return 1;
  }
  const auto& inputs = (*model)->inputs();
  std::vector<bool> fed;
  if (!load_npy_inputs(**session, **model, args.all("--input"), &fed, &err)) {
    std::fprintf(stderr, "synet infer: %s\n", err.c_str());
    return 1;
  }
  for (size_t i = 0; i < inputs.size(); ++i) {
    if (!fed[i]) {
      std::fprintf(stderr, "synet infer: no data for input '%s' (%s %s); pass --input %s=FILE.npy\n",
                   inputs[i].name.c_str(), dtype_name(inputs[i].dtype), inputs[i].shape.to_string().c_str(),
                   inputs[i].name.c_str());
      return 2;
    }
  }
  Status st = (*session)->run();
  if (!st.ok()) {
    std::fprintf(stderr, "synet infer: %s\n", st.to_string().c_str());
    return 1;
  }
  const std::string dir = args.get("--output");
  if (!ensure_dir(dir, &err)) {
    std::fprintf(stderr, "synet infer: %s\n", err.c_str());
    return 1;
  }
  for (const auto& out : (*model)->outputs()) {
    auto view = (*session)->output(out.name);
    if (!view.ok()) {
      std::fprintf(stderr, "synet infer: %s\n", view.status().to_string().c_str());
      return 1;
    }
    const std::string path = dir + "/" + file_name_for(out.name);
    Status ws = write_npy(path, view->dtype, view->shape, view->ptr);
    if (!ws.ok()) {
      std::fprintf(stderr, "synet infer: %s\n", ws.to_string().c_str());
      return 1;
    }
    std::printf("%s: %s %s -> %s\n", out.name.c_str(), dtype_name(view->dtype), view->shape.to_string().c_str(),
                path.c_str());
  }
  return 0;
}

}  // namespace synet::cli
