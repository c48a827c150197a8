#include "teach/teach.h"

#include <functional>
#include <memory>
#include <new>
#include <string>

#include "teach/teach.hpp"

struct teach_model {
  teach::Model model;
};
struct teach_motion {
  teach::Motion motion;
};
struct teach_session {
  teach::Session session;
  double fps;  // the model's, for seconds
};
struct teach_report {
  std::vector<teach::PromptReport> prompts;
  std::vector<std::string> notes;  // far_note of each far prompt, "" otherwise
};

static_assert(int(teach::Method::joint) == TEACH_METHOD_JOINT && int(teach::Align::none) == TEACH_ALIGN_NONE &&
                  int(teach::Format::gif) == TEACH_FORMAT_GIF && int(teach::Format::npz) == TEACH_FORMAT_NPZ,
              "the C enums mirror teach/core/enums.h");
static_assert(int(teach::Verdict::known) == TEACH_VERDICT_KNOWN && int(teach::Verdict::far) == TEACH_VERDICT_FAR,
              "the C verdicts mirror teach/core/enums.h");

namespace {

thread_local std::string last_error;

teach_status fail(teach_status s, const std::string& message) {
  last_error = message;
  return s;
}

// A caller's mistake in the arguments (TEACH_ERROR_INVALID_ARGUMENT).
struct InvalidArgument : teach::Error {
  using teach::Error::Error;
};

// Runs fn, turning every exception into a status and a message.
template <class Fn>
teach_status guarded(Fn&& fn) {
  try {
    last_error.clear();
    fn();
    return TEACH_OK;
  } catch (const InvalidArgument& e) {
    return fail(TEACH_ERROR_INVALID_ARGUMENT, e.what());
  } catch (const std::bad_alloc&) {
    return fail(TEACH_ERROR_OUT_OF_MEMORY, "out of memory");
  } catch (const std::exception& e) {
    return fail(TEACH_ERROR_FAILED, e.what());
  } catch (...) {
    return fail(TEACH_ERROR_FAILED, "unknown error");
  }
}

// The k-th nearest text of prompt i, or null when either is out of range.
const teach::NearText* nearest(const teach_report* r, size_t i, size_t k) {
  return r && i < r->prompts.size() && k < r->prompts[i].nearest.size() ? &r->prompts[i].nearest[k] : nullptr;
}

// The C options as the C++ API's; one-line errors name the function.
teach::GenerateOptions options_of(const teach_generate_options* opt, const char* fn) {
  teach::GenerateOptions g;
  if (!opt) return g;
  if (opt->struct_size < sizeof(teach_generate_options))
    throw InvalidArgument(std::string(fn) + ": options not initialized (call teach_generate_options_init)");
  if (int(opt->align) < 0 || int(opt->align) > 2)
    throw InvalidArgument(std::string(fn) + ": unknown alignment " + std::to_string(int(opt->align)));
  g.slerp_window = opt->slerp_window;
  g.align = teach::Align(int(opt->align));
  g.mean = opt->mean != 0;
  g.seed = opt->seed;
  g.threads = opt->threads;
  g.ground = opt->ground != 0;
  return g;
}

teach_status session_append(teach_session* s, const char* text, const std::function<int64_t()>& frames,
                            teach_motion** out, const char* fn) {
  if (!out) return fail(TEACH_ERROR_INVALID_ARGUMENT, std::string(fn) + ": out is NULL");
  *out = nullptr;
  if (!s || !text) return fail(TEACH_ERROR_INVALID_ARGUMENT, std::string(fn) + ": a NULL argument");
  return guarded([&] { *out = new teach_motion{s->session.append({text, frames()})}; });
}

}  // namespace

extern "C" {

int teach_api_version(void) { return TEACH_API_VERSION; }
const char* teach_version(void) { return teach::version(); }
const char* teach_last_error(void) { return last_error.c_str(); }

// API 3's `ground` took the padding after `threads`: on 64-bit targets the struct kept its
// size, and programs built against API 2 (which call teach_generate_options_init) get grounding
// on. (On 32-bit targets it grew by 4 bytes: there an API 2 struct_size is refused.)
static_assert(sizeof(void*) != 8 || sizeof(teach_generate_options) == 32);

void teach_generate_options_init(teach_generate_options* opt) {
  if (!opt) return;
  *opt = teach_generate_options{};
  opt->struct_size = sizeof(teach_generate_options);
  opt->slerp_window = -1;
  opt->align = TEACH_ALIGN_FULL;
  opt->ground = 1;
}

teach_status teach_model_load(const char* path, const char* text_encoder_dir, teach_model** out) {
  if (!out) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_model_load: out is NULL");
  *out = nullptr;
  return guarded([&] {
    teach::LoadOptions lo;
    if (text_encoder_dir) lo.text_encoder_dir = text_encoder_dir;
    *out = new teach_model{teach::Model::load(path ? std::filesystem::path(path) : teach::default_model_path(), lo)};
  });
}

void teach_model_free(teach_model* model) { delete model; }

teach_method teach_model_method(const teach_model* model) {
  return model ? teach_method(int(model->model.method())) : TEACH_METHOD_TEACH;
}
double teach_model_fps(const teach_model* model) { return model ? model->model.fps() : 0.0; }
int64_t teach_model_sentence_dim(const teach_model* model) { return model ? model->model.sentence_dim() : 0; }

teach_status teach_generate(const teach_model* model, const teach_action* actions, size_t n_actions,
                            const teach_generate_options* opt, teach_motion** out) {
  if (!out) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_generate: out is NULL");
  *out = nullptr;
  if (!model) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_generate: model is NULL");
  if (!actions && n_actions) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_generate: actions is NULL");
  return guarded([&] {
    const auto g = options_of(opt, "teach_generate");
    std::vector<teach::Action> acts;
    for (size_t i = 0; i < n_actions; ++i) {
      const std::string where = "action " + std::to_string(i + 1);
      if (!actions[i].text) throw teach::Error(where + ": text is NULL");
      acts.push_back({actions[i].text, teach::seconds_to_frames(actions[i].seconds, where, model->model.fps())});
    }
    *out = new teach_motion{model->model.generate(acts, g)};
  });
}

teach_status teach_encode_text(const teach_model* model, const char* const* texts, size_t n, float* out,
                               size_t out_len) {
  if (!model || (!texts && n) || (!out && n))
    return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_encode_text: a NULL argument");
  const size_t dim = size_t(model->model.sentence_dim());
  if (out_len < n * dim)
    return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_encode_text: out holds " + std::to_string(out_len) + " floats, " +
                                                  std::to_string(n * dim) + " needed");
  return guarded([&] {
    std::vector<std::string> t;
    for (size_t i = 0; i < n; ++i) {
      if (!texts[i]) throw teach::Error("teach_encode_text: text " + std::to_string(i + 1) + " is NULL");
      t.emplace_back(texts[i]);
    }
    const auto e = model->model.encode_text(t);
    std::copy(e.begin(), e.end(), out);
  });
}

teach_status teach_explain(const teach_model* model, const char* const* prompts, size_t n, teach_report** out) {
  if (!out) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_explain: out is NULL");
  *out = nullptr;
  if (!model || (!prompts && n)) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_explain: a NULL argument");
  return guarded([&] {
    std::vector<std::string> p;
    for (size_t i = 0; i < n; ++i) {
      if (!prompts[i]) throw teach::Error("teach_explain: prompt " + std::to_string(i + 1) + " is NULL");
      p.emplace_back(prompts[i]);
    }
    auto r = std::make_unique<teach_report>();
    r->prompts = model->model.explain(p);
    for (const auto& x : r->prompts) r->notes.push_back(x.verdict == teach::Verdict::far ? teach::far_note(x) : "");
    *out = r.release();
  });
}

void teach_report_free(teach_report* report) { delete report; }
size_t teach_report_count(const teach_report* r) { return r ? r->prompts.size() : 0; }
const char* teach_report_prompt(const teach_report* r, size_t i) {
  return r && i < r->prompts.size() ? r->prompts[i].prompt.c_str() : nullptr;
}
teach_verdict teach_report_verdict(const teach_report* r, size_t i) {
  return r && i < r->prompts.size() ? teach_verdict(int(r->prompts[i].verdict)) : TEACH_VERDICT_FAR;
}
const char* teach_report_note(const teach_report* r, size_t i) {
  return r && i < r->notes.size() ? r->notes[i].c_str() : nullptr;
}
size_t teach_report_nearest_count(const teach_report* r, size_t i) {
  return r && i < r->prompts.size() ? r->prompts[i].nearest.size() : 0;
}
const char* teach_report_nearest_text(const teach_report* r, size_t i, size_t k) {
  const auto* t = nearest(r, i, k);
  return t ? t->text.c_str() : nullptr;
}
double teach_report_nearest_similarity(const teach_report* r, size_t i, size_t k) {
  const auto* t = nearest(r, i, k);
  return t ? t->similarity : 0.0;
}
int64_t teach_report_nearest_pairs(const teach_report* r, size_t i, size_t k) {
  const auto* t = nearest(r, i, k);
  return t ? t->pairs : 0;
}
double teach_report_nearest_seconds(const teach_report* r, size_t i, size_t k) {
  const auto* t = nearest(r, i, k);
  return t ? t->seconds : 0.0;
}

void teach_motion_free(teach_motion* motion) { delete motion; }
int64_t teach_motion_frames(const teach_motion* m) { return m ? m->motion.frames : 0; }
double teach_motion_fps(const teach_motion* m) { return m ? m->motion.fps : 0.0; }
const double* teach_motion_joints(const teach_motion* m) { return m ? m->motion.joints.data() : nullptr; }
const double* teach_motion_rotations(const teach_motion* m) { return m ? m->motion.rots.data() : nullptr; }
const double* teach_motion_translation(const teach_motion* m) { return m ? m->motion.transl.data() : nullptr; }
size_t teach_motion_action_count(const teach_motion* m) { return m ? m->motion.texts.size() : 0; }
const char* teach_motion_action_text(const teach_motion* m, size_t i) {
  return m && i < m->motion.texts.size() ? m->motion.texts[i].c_str() : nullptr;
}
int64_t teach_motion_action_frames(const teach_motion* m, size_t i) {
  return m && i < m->motion.lengths.size() ? m->motion.lengths[i] : 0;
}

teach_status teach_motion_save(const teach_motion* motion, const char* path, teach_format format) {
  if (!motion || !path) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_motion_save: a NULL argument");
  if (int(format) < -1 || int(format) > 6)
    return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_motion_save: unknown format " + std::to_string(int(format)));
  return guarded([&] {
    if (format == TEACH_FORMAT_FROM_EXTENSION)
      teach::save(motion->motion, path);
    else
      teach::save(motion->motion, path, teach::Format(int(format)));
  });
}

teach_status teach_motion_save_as(const teach_motion* motion, const char* path, const char* format) {
  if (!motion || !path) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_motion_save_as: a NULL argument");
  return guarded([&] {
    if (format)
      teach::save(motion->motion, path, std::string(format));
    else
      teach::save(motion->motion, path);
  });
}

teach_status teach_session_open(const teach_model* model, const teach_generate_options* opt, int64_t max_actions,
                                int64_t max_frames, teach_session** out) {
  if (!out) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_session_open: out is NULL");
  *out = nullptr;
  if (!model) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_session_open: model is NULL");
  if (max_actions < 0 || max_frames < 0)
    return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_session_open: negative limits");
  return guarded([&] {
    teach::SessionLimits limits;
    if (max_actions > 0) limits.max_actions = max_actions;
    limits.max_frames = max_frames;
    *out = new teach_session{model->model.session(options_of(opt, "teach_session_open"), limits), model->model.fps()};
  });
}

void teach_session_free(teach_session* session) { delete session; }

teach_status teach_session_append(teach_session* session, const char* text, double seconds, teach_motion** out) {
  return session_append(
      session, text,
      [&] {
        return teach::seconds_to_frames(seconds, "action " + std::to_string(session->session.actions() + 1),
                                        session->fps);
      },
      out, "teach_session_append");
}

teach_status teach_session_append_frames(teach_session* session, const char* text, int64_t frames, teach_motion** out) {
  return session_append(
      session, text, [&] { return frames; }, out, "teach_session_append_frames");
}

teach_status teach_session_finish(teach_session* session, teach_motion** out) {
  if (!out) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_session_finish: out is NULL");
  *out = nullptr;
  if (!session) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_session_finish: session is NULL");
  return guarded([&] { *out = new teach_motion{session->session.finish()}; });
}

teach_status teach_session_motion(const teach_session* session, teach_motion** out) {
  if (!out) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_session_motion: out is NULL");
  *out = nullptr;
  if (!session) return fail(TEACH_ERROR_INVALID_ARGUMENT, "teach_session_motion: session is NULL");
  return guarded([&] { *out = new teach_motion{session->session.motion()}; });
}

void teach_session_reset(teach_session* session) {
  if (session) session->session.reset();
}
size_t teach_session_action_count(const teach_session* session) {
  return session ? size_t(session->session.actions()) : 0;
}
int64_t teach_session_frames(const teach_session* session) { return session ? session->session.frames() : 0; }
int64_t teach_session_held_back(const teach_session* session) { return session ? session->session.held_back() : 0; }

}  // extern "C"
