#include "bench_ort.h"

#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>

extern char** environ;

namespace synet::cli {

namespace {

bool is_file(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// The value of "key":"..." in one line of the script's JSON (its messages
// escape only quotes and backslashes in practice); "" when absent.
std::string json_string_field(const std::string& line, const std::string& key) {
  const std::string pat = "\"" + key + "\":\"";
  size_t i = line.find(pat);
  if (i == std::string::npos) return "";
  std::string out;
  for (i += pat.size(); i < line.size() && line[i] != '"'; ++i) {
    if (line[i] == '\\' && i + 1 < line.size()) {
      ++i;
      out += line[i] == 'n' ? ' ' : line[i];
    } else {
      out += line[i];
    }
  }
  return out;
}

// The numbers of "ms":[a,b,...]; false when the line has no such array.
bool json_number_array(const std::string& line, const std::string& key, std::vector<double>* out) {
  size_t i = line.find("\"" + key + "\":[");
  if (i == std::string::npos) return false;
  const char* p = line.c_str() + i + key.size() + 4;
  while (*p != '\0' && *p != ']') {
    char* end = nullptr;
    double v = std::strtod(p, &end);
    if (end == p) return false;
    out->push_back(v);
    p = end;
    if (*p == ',') ++p;
  }
  return *p == ']';
}

}  // namespace

std::string find_ort_script() {
  if (const char* env = std::getenv("SYNET_ORT_BENCH"); env != nullptr && *env != '\0') return env;
  std::vector<std::string> candidates;
  char exe[PATH_MAX];
  ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) {
    exe[n] = '\0';
    std::string dir(exe);
    dir = dir.substr(0, dir.find_last_of('/'));
    for (int up = 0; up < 4 && !dir.empty(); ++up) {
      candidates.push_back(dir + "/bench/ort/ort_bench.mjs");
      dir = dir.substr(0, dir.find_last_of('/'));
    }
  }
  candidates.push_back("bench/ort/ort_bench.mjs");
  for (const auto& c : candidates)
    if (is_file(c)) return c;
  return "";
}

std::unique_ptr<OrtProcess> OrtProcess::start(const OrtOptions& options, std::string* error) {
  const std::string script = options.script.empty() ? find_ort_script() : options.script;
  if (script.empty() || !is_file(script)) {
    *error = "not available: cannot find bench/ort/ort_bench.mjs (set SYNET_ORT_BENCH or --ort-script)";
    return nullptr;
  }
  std::vector<std::string> args = {options.node, script, "--model", options.model, "--threads",
                                   std::to_string(options.threads), "--warmup", std::to_string(options.warmup),
                                   "--serve"};
  for (const auto& in : options.inputs) {
    args.push_back("--input");
    args.push_back(in.name + "=" + in.path);
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  int in_pipe[2], out_pipe[2];
  if (::pipe(in_pipe) != 0) {
    *error = std::string("pipe: ") + std::strerror(errno);
    return nullptr;
  }
  if (::pipe(out_pipe) != 0) {
    *error = std::string("pipe: ") + std::strerror(errno);
    ::close(in_pipe[0]);
    ::close(in_pipe[1]);
    return nullptr;
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, in_pipe[0], STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&fa, out_pipe[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&fa, in_pipe[1]);
  posix_spawn_file_actions_addclose(&fa, out_pipe[0]);
  pid_t pid = -1;
  int rc = posix_spawnp(&pid, options.node.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(in_pipe[0]);
  ::close(out_pipe[1]);
  if (rc != 0) {
    ::close(in_pipe[1]);
    ::close(out_pipe[0]);
    *error = "not available: cannot run '" + options.node + "': " + std::strerror(rc);
    return nullptr;
  }
  // A child that dies must surface as an error from write(), not kill us.
  ::signal(SIGPIPE, SIG_IGN);
  std::unique_ptr<OrtProcess> p(new OrtProcess());
  p->pid_ = pid;
  p->to_child_ = ::fdopen(in_pipe[1], "w");
  p->from_child_ = ::fdopen(out_pipe[0], "r");
  std::string line;
  while (p->read_line(&line)) {
    if (std::string e = json_string_field(line, "error"); !e.empty()) {
      *error = e;
      return nullptr;
    }
    if (line.find("\"ready\":true") != std::string::npos) {
      p->version_ = json_string_field(line, "ort_version");
      return p;
    }
  }
  *error = "the ONNX Runtime script exited before it was ready (is node installed? see its stderr)";
  return nullptr;
}

bool OrtProcess::read_line(std::string* line) {
  line->clear();
  if (from_child_ == nullptr) return false;
  int c;
  while ((c = std::fgetc(from_child_)) != EOF && c != '\n') *line += static_cast<char>(c);
  return c == '\n' || !line->empty();
}

bool OrtProcess::run_block(int count, std::vector<double>* ms, std::string* error) {
  if (to_child_ == nullptr || std::fprintf(to_child_, "run %d\n", count) < 0 || std::fflush(to_child_) != 0) {
    *error = "the ONNX Runtime process is gone";
    return false;
  }
  std::string line;
  if (!read_line(&line)) {
    *error = "the ONNX Runtime process exited mid-benchmark";
    return false;
  }
  if (std::string e = json_string_field(line, "error"); !e.empty()) {
    *error = e;
    return false;
  }
  std::vector<double> got;
  if (!json_number_array(line, "ms", &got) || got.size() != static_cast<size_t>(count)) {
    *error = "unexpected reply from the ONNX Runtime script: " + line;
    return false;
  }
  ms->insert(ms->end(), got.begin(), got.end());
  return true;
}

OrtProcess::~OrtProcess() {
  if (to_child_ != nullptr) {
    std::fputs("quit\n", to_child_);
    std::fclose(to_child_);  // end of input also makes the script exit
  }
  if (from_child_ != nullptr) std::fclose(from_child_);
  if (pid_ > 0) {
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
}

}  // namespace synet::cli
