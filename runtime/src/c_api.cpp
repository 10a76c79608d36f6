// The C API is a thin shell over the C++ one: handles wrap shared/unique
// pointers, Status becomes a code plus a thread-local message.
#include "synet/synet_c.h"

#include <cstring>
#include <string>

#include "synet/synet.h"

struct synet_model {
  std::shared_ptr<const synet::Model> model;
};
struct synet_session {
  std::unique_ptr<synet::Session> session;
};

namespace {

thread_local std::string g_last_error;

synet_status fail(const synet::Status& s) {
  g_last_error = s.to_string();
  return static_cast<synet_status>(s.code());
}

synet_status fail_arg(const char* msg) {
  g_last_error = std::string("invalid argument: ") + msg;
  return SYNET_INVALID_ARGUMENT;
}

}  // namespace

extern "C" {

const char* synet_last_error(void) { return g_last_error.c_str(); }

synet_status synet_model_load(const char* path, synet_model** out_model) {
  if (path == nullptr || out_model == nullptr) return fail_arg("path and out_model must not be NULL");
  *out_model = nullptr;
  auto m = synet::Model::load(path);
  if (!m.ok()) return fail(m.status());
  *out_model = new synet_model{std::move(m).value()};
  return SYNET_OK;
}

synet_status synet_model_from_buffer(const void* bytes, size_t size, synet_model** out_model) {
  if (bytes == nullptr || out_model == nullptr) return fail_arg("bytes and out_model must not be NULL");
  *out_model = nullptr;
  auto m = synet::Model::from_buffer(std::span<const std::byte>(static_cast<const std::byte*>(bytes), size));
  if (!m.ok()) return fail(m.status());
  *out_model = new synet_model{std::move(m).value()};
  return SYNET_OK;
}

void synet_model_free(synet_model* model) { delete model; }

synet_status synet_model_arena_bytes(const synet_model* model, int num_threads, size_t* out_bytes) {
  if (model == nullptr || out_bytes == nullptr) return fail_arg("model and out_bytes must not be NULL");
  synet::SessionOptions opt;
  opt.num_threads = num_threads;
  auto plan = synet::Session::plan_arena(*model->model, opt);
  if (!plan.ok()) return fail(plan.status());
  *out_bytes = plan->arena_bytes;
  return SYNET_OK;
}

synet_status synet_session_create(const synet_model* model, int num_threads, void* arena, size_t arena_bytes,
                                  synet_session** out_session) {
  if (model == nullptr || out_session == nullptr) return fail_arg("model and out_session must not be NULL");
  *out_session = nullptr;
  synet::SessionOptions opt;
  opt.num_threads = num_threads;
  if (arena != nullptr) opt.arena = std::span<std::byte>(static_cast<std::byte*>(arena), arena_bytes);
  auto s = synet::Session::create(model->model, opt);
  if (!s.ok()) return fail(s.status());
  *out_session = new synet_session{std::move(s).value()};
  return SYNET_OK;
}

void synet_session_free(synet_session* session) { delete session; }

synet_status synet_session_set_input(synet_session* session, const char* name, const void* data, size_t nbytes) {
  if (session == nullptr || name == nullptr || data == nullptr) return fail_arg("session, name and data must not be NULL");
  auto view = session->session->input(name);
  if (!view.ok()) return fail(view.status());
  if (view->nbytes() != nbytes)
    return fail_arg(("input '" + std::string(name) + "' has " + std::to_string(view->nbytes()) + " bytes, " +
                     std::to_string(nbytes) + " given").c_str());
  std::memcpy(view->ptr, data, nbytes);
  return SYNET_OK;
}

synet_status synet_session_get_output(const synet_session* session, const char* name, void* data, size_t nbytes) {
  if (session == nullptr || name == nullptr || data == nullptr) return fail_arg("session, name and data must not be NULL");
  auto view = session->session->output(name);
  if (!view.ok()) return fail(view.status());
  if (view->nbytes() != nbytes)
    return fail_arg(("output '" + std::string(name) + "' has " + std::to_string(view->nbytes()) + " bytes, " +
                     std::to_string(nbytes) + " given").c_str());
  std::memcpy(data, view->ptr, nbytes);
  return SYNET_OK;
}

synet_status synet_session_run(synet_session* session) {
  if (session == nullptr) return fail_arg("session must not be NULL");
  synet::Status s = session->session->run();
  return s.ok() ? SYNET_OK : fail(s);
}

}  // extern "C"
