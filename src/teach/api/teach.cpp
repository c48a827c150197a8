#include "teach/teach.hpp"

#include <algorithm>
#include <sstream>
#include <thread>

#include "teach/body/skeleton.h"
#include "teach/core/text_rule.h"
#include "teach/formats/model_file.h"
#include "teach/generate/generator.h"
#include "teach/generate/session.h"
#include "teach/infer/kernels.h"
#include "teach/io/format_registry.h"
#include "teach/io/result_npz.h"
#include "teach/runtime/runtime.h"
#include "teach/text/use_lite.h"
#include "teach/text/vocabulary.h"

namespace teach {

struct Model::Impl {
  std::filesystem::path path;
  std::shared_ptr<const generate::Generator> gen;
};

struct Session::Impl {
  generate::Session session;
};

struct SentenceEncoder::Impl {
  std::shared_ptr<text::UseLiteEncoder> enc;
};

namespace {

generate::GenerateOptions to_internal(const GenerateOptions& o, const formats::ModelMeta& meta) {
  generate::GenerateOptions g;
  g.slerp_window = o.slerp_window < 0 ? meta.slerp_window : o.slerp_window;
  g.align = o.align;
  g.mean = o.mean;
  g.ground = o.ground;
  g.seed = o.seed;
  g.threads = o.threads > 0 ? o.threads : default_threads();
  return g;
}

// Texts to encode under the text rule, named by their place.
std::vector<std::string> checked_texts(const std::vector<std::string>& texts) {
  std::vector<std::string> out;
  for (size_t i = 0; i < texts.size(); ++i)
    out.push_back(checked_text(texts[i], "encode_text: text " + std::to_string(i + 1)));
  return out;
}

}  // namespace

const char* version() { return TEACH_VERSION; }

std::filesystem::path default_model_path() { return shipped_model_path(Method::teach); }

std::filesystem::path shipped_model_path(Method method) {
  return data_dir() / "models" / std::string(to_string(method)) / "model.safetensors";
}

std::vector<std::string> joint_names() { return {body::kJointNames.begin(), body::kJointNames.end()}; }
std::vector<int> joint_parents() { return {body::kParents.begin(), body::kParents.end()}; }
std::vector<double> joint_rest_offsets() {
  std::vector<double> out;
  for (const auto& o : body::kRestOffsets) out.insert(out.end(), o.begin(), o.end());
  return out;
}
std::vector<double> yup_to_zup() {
  std::vector<double> out;
  for (const auto& r : body::kYupToZup) out.insert(out.end(), r.begin(), r.end());
  return out;
}

std::string json_of(const PromptReport& r) { return text::to_json(r).dump(); }

std::vector<VocabularyEntry> model_vocabulary(const std::filesystem::path& model_file) {
  return formats::read_model_file(model_file).meta.vocabulary.entries;
}

Model Model::load(const std::filesystem::path& path, const LoadOptions& opt) {
  auto impl = std::make_shared<Impl>();
  impl->path = path;
  impl->gen = std::make_shared<const generate::Generator>(path, text::make_default_text_encoder(opt.text_encoder_dir));
  return Model(std::move(impl));
}

Method Model::method() const { return impl_->gen->method(); }
double Model::fps() const { return impl_->gen->meta().fps; }
int64_t Model::past_frames() const { return impl_->gen->model_config().past_frames(); }
int64_t Model::default_slerp_window() const { return impl_->gen->meta().slerp_window; }
int64_t Model::max_action_frames() const { return generate::kMaxActionFrames; }
int64_t Model::max_total_frames() const {
  return traits(method()).one_pass ? impl_->gen->max_frames() : 100 * generate::kMaxActionFrames;
}
const std::filesystem::path& Model::path() const { return impl_->path; }
const std::vector<VocabularyEntry>& Model::vocabulary() const { return impl_->gen->meta().vocabulary.entries; }

// The common actions installed with the library (labels/common_actions.txt), read once; none
// where the data folder has no such file.
namespace {
const std::vector<std::string>& common_actions() {
  static const std::vector<std::string> actions = [] {
    const auto path = data_dir() / "labels" / "common_actions.txt";
    return std::filesystem::exists(path) ? text::load_common_actions(path) : std::vector<std::string>{};
  }();
  return actions;
}
}  // namespace

std::vector<PromptReport> Model::explain(const std::vector<std::string>& prompts, int threads) const {
  return text::explain_prompts(prompts, impl_->gen->meta().vocabulary, impl_->gen->text_encoder(), impl_->path.string(),
                               threads > 0 ? threads : default_threads(), common_actions());
}

void Model::validate(const std::vector<Action>& actions, const GenerateOptions& opt) const {
  impl_->gen->validate(actions, to_internal(opt, impl_->gen->meta()));
}

Motion Model::generate(const std::vector<Action>& actions, const GenerateOptions& opt) const {
  // The text rule (core/text_rule.h): generate's validation refuses control characters; a tab
  // becomes a space.
  std::vector<Action> spaced = actions;
  for (auto& a : spaced) std::replace(a.text.begin(), a.text.end(), '\t', ' ');
  return impl_->gen->generate(spaced, to_internal(opt, impl_->gen->meta()));
}

Session Model::session(const GenerateOptions& opt, const SessionLimits& limits) const {
  generate::SessionLimits l;
  l.max_actions = limits.max_actions;
  l.max_frames = limits.max_frames > 0 ? limits.max_frames : max_total_frames();
  return Session(std::make_unique<Session::Impl>(
      Session::Impl{generate::Session(impl_->gen, to_internal(opt, impl_->gen->meta()), l)}));
}

Session::Session(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Session::Session(Session&&) noexcept = default;
Session& Session::operator=(Session&&) noexcept = default;
Session::~Session() = default;
Motion Session::append(const Action& action) { return impl_->session.append(action); }
Motion Session::finish() { return impl_->session.finish(); }
Motion Session::motion() const { return impl_->session.motion(); }
void Session::reset() { impl_->session.reset(); }
int64_t Session::actions() const { return impl_->session.actions(); }
int64_t Session::frames() const { return impl_->session.frames(); }
int64_t Session::pending_frames() const { return impl_->session.pending_frames(); }
int64_t Session::held_back() const { return impl_->session.held_back(); }
bool Session::finished() const { return impl_->session.finished(); }

std::vector<float> Model::encode_text(const std::vector<std::string>& texts, int threads) const {
  return impl_->gen->text_encoder().embed(checked_texts(texts), threads > 0 ? threads : default_threads());
}

int64_t Model::sentence_dim() const { return impl_->gen->text_encoder().sentence_dim(); }

SentenceEncoder SentenceEncoder::load(const std::filesystem::path& dir) {
  auto impl = std::make_shared<Impl>();
  impl->enc = std::make_shared<text::UseLiteEncoder>(dir);
  return SentenceEncoder(std::move(impl));
}

int64_t SentenceEncoder::dim() const { return impl_->enc->sentence_dim(); }

std::vector<float> SentenceEncoder::encode(const std::vector<std::string>& texts, int threads) const {
  return impl_->enc->embed(checked_texts(texts), threads > 0 ? threads : default_threads());
}

std::vector<std::pair<std::string, int32_t>> SentenceEncoder::tokens(const std::string& text) const {
  std::vector<std::pair<std::string, int32_t>> out;
  for (int32_t id : impl_->enc->tokenizer().encode(text)) out.emplace_back(impl_->enc->tokenizer().piece(id), id);
  return out;
}

double similarity(const float* a, const float* b, int64_t n) { return text::cosine_similarity(a, b, n); }

std::string name_of(Method m) { return std::string(to_string(m)); }
std::string name_of(Align a) { return std::string(to_string(a)); }
std::string name_of(Format f) { return std::string(to_string(f)); }
std::string name_of(Verdict v) { return std::string(to_string(v)); }
Method method_named(const std::string& name) { return parse_method(name); }
Align align_named(const std::string& name) { return parse_align(name); }
Format format_named(const std::string& name) { return parse_format(name); }
std::vector<std::string> method_names() { return names_of<Method>(); }
std::vector<std::string> align_names() { return names_of<Align>(); }
std::vector<std::string> format_names() {
  std::vector<std::string> out;
  for (const auto& f : io::format_specs()) out.push_back(f.name);
  return out;
}

Motion load_motion(const std::filesystem::path& path) { return io::load_result_npz(path); }

int configure_process() { return configure_runtime(); }

std::string runtime_report() {
  std::ostringstream o;
  o << "teach " << TEACH_VERSION << "\n"
    << "kernels: " << infer::kernels().name << " (own GEMM micro-kernels; no LibTorch, no BLAS)\n"
    << "threads: " << default_threads() << " (hardware " << std::thread::hardware_concurrency() << ")\n";
  return o.str();
}

}  // namespace teach
