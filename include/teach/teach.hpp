// The public C++ API of libteach: TEACH text-to-motion generation on the torch-free inference
// core, the exporters and the sentence encoder. Self-contained: it includes only standard
// headers and teach.h, and every type in it is its own (the library's internals use these
// value types too). Front ends (the teach CLI's generate, render and explain, the Python
// module, the server) use this header; everything behind it may change.
//
//   auto model = teach::Model::load();                                   // the shipped TEACH model
//   auto motion = model.generate({{"walk", 90}, {"wave hello", 60}});     // frames at 30 fps
//   teach::save(motion, "out.glb");                                      // format from the extension
//
// Errors are teach::Error exceptions with a one-line message.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "teach/teach.h"

namespace teach {

// The C API's version (teach.h); the C++ API follows the library's version().
inline constexpr int kApiVersion = TEACH_API_VERSION;
TEACH_API const char* version();  // "0.3.0"

// Every user-facing failure; its message is one line naming the problem.
class TEACH_API Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

enum class Method { teach, independent, joint };
enum class Align { full, translation, none };
enum class Format { npz, amass, bvh, glb, html, mp4, gif };
// How close a prompt is to the model's training texts (docs/EXPLAIN.md).
enum class Verdict { known, near, far };

// The names of the values ("teach", "full", "npz", "known"), the value of a name (a one-line error
// listing the names for another), and every name in order (for help texts and checks).
TEACH_API std::string name_of(Method m);
TEACH_API std::string name_of(Align a);
TEACH_API std::string name_of(Format f);
TEACH_API std::string name_of(Verdict v);
TEACH_API Method method_named(const std::string& name);
TEACH_API Align align_named(const std::string& name);
TEACH_API Format format_named(const std::string& name);
TEACH_API std::vector<std::string> method_names();
TEACH_API std::vector<std::string> align_names();
TEACH_API std::vector<std::string> format_names();  // every output format's, registered ones too

// One instruction of a sequence: its text and duration in frames.
struct Action {
  std::string text;
  int64_t frames = 0;
};

// A generated (or loaded) motion on the 22-joint SMPL body, Z up, metres.
struct Motion {
  double fps = 30;
  int64_t frames = 0;
  // Per frame: global root orientation then 21 local rotations, row-major 3x3 each:
  // rots[((t * 22 + j) * 9) + r * 3 + c].
  std::vector<double> rots;
  std::vector<double> transl;  // frames x 3
  std::vector<double> joints;  // frames x 22 x 3, world positions (FK of rots + transl)
  std::vector<std::string> texts;
  std::vector<int64_t> lengths;  // frames of each action; they sum to `frames`

  // Index of the action a frame belongs to.
  int action_at(int64_t frame) const {
    int64_t end = 0;
    for (size_t i = 0; i < lengths.size(); ++i) {
      end += lengths[i];
      if (frame < end) return int(i);
    }
    return lengths.empty() ? -1 : int(lengths.size()) - 1;
  }
  // The position of joint j at frame t.
  std::array<double, 3> joint(int64_t t, int j) const {
    const double* p = &joints[size_t((t * 22 + j) * 3)];
    return {p[0], p[1], p[2]};
  }
};

// The body: joint names (SMPL's), parents, rest offsets (22 x 3, metres, SMPL's Y-up body frame)
// and the turn from that frame to teach's Z-up world (3 x 3, row-major).
inline constexpr int kNumJoints = 22;
TEACH_API std::vector<std::string> joint_names();
TEACH_API std::vector<int> joint_parents();
TEACH_API std::vector<double> joint_rest_offsets();
TEACH_API std::vector<double> yup_to_zup();

// A text a model was trained on, with its training pairs and seconds of motion; a paraphrase it
// trained on in place of a label names the label.
struct VocabularyEntry {
  std::string text;
  int64_t pairs = 0;
  double seconds = 0;
  std::string paraphrase_of;
  bool operator==(const VocabularyEntry&) const = default;
};

// teach explain: a prompt's nearest training texts under the model's text encoder and a verdict
// (known: the text itself, or a paraphrase it trained on; near: as close as a paraphrase; far).
inline constexpr double kKnownSimilarity = 0.99;
inline constexpr double kNearSimilarity = 0.70;
struct NearText {
  std::string text;
  double similarity = 0;      // cosine similarity to the prompt
  int64_t pairs = 0;          // training pairs of the text
  double seconds = 0;         // seconds of its training motion
  std::string paraphrase_of;  // the label a trained paraphrase stands for
};
struct PromptReport {
  std::string prompt;
  Verdict verdict = Verdict::far;
  std::vector<NearText> nearest;  // most similar first, at most 5
  // A common action the prompt asks for (share/teach/labels/common_actions.txt) that no training
  // text of the model is near: the model has no recordings of it (verdict far); else "".
  std::string absent;
};
// "note: 'sit down' is far from what this model was trained on; nearest: 'walk' (0.41)" (or, for an
// absent action, "note: this model's training data has no recordings of 'sit down'; ..."), or "".
TEACH_API std::string far_note(const PromptReport& r);
// {"prompt", "verdict", "nearest": [...], "note"}: teach explain --json's objects, as JSON text.
TEACH_API std::string json_of(const PromptReport& r);

struct GenerateOptions {
  int64_t slerp_window = -1;  // W in frames (0 disables Slerp); -1: the model's default
  Align align = Align::full;
  bool mean = false;   // decode the mean latent instead of a sample
  uint64_t seed = 0;   // the noise stream of the sample (docs/GENERATION.md)
  int threads = 0;     // 0: TEACH_THREADS, else every hardware thread
  bool ground = true;  // foot grounding (docs/GENERATION.md): feet on the floor where they touch it
};

struct LoadOptions {
  // Folder of the text encoder the model was trained with (USE-Lite's dist/ folder); empty:
  // the one installed with the library, else $TEACH_USE_DIR, else the setup cache.
  std::filesystem::path text_encoder_dir;
};

struct ExportOptions {
  double bvh_scale = 1.0;  // BVH units per metre (1: metres, 100: centimetres)
  int video_width = 640, video_height = 480;
  bool video_progress = false;  // MP4/GIF: a progress bar on stderr when it is a terminal
};

// Actions from "TEXT SECONDS" argument pairs, or from a file: FlowMDM .json, .csv
// (text,seconds) or lines "text # seconds" ("-" reads standard input).
TEACH_API std::vector<Action> actions_from_args(const std::vector<std::string>& args, double fps = 30);
TEACH_API std::vector<Action> actions_from_file(const std::filesystem::path& path, double fps = 30);
// Seconds -> frames (rounded), with a one-line error naming `where` and the bad value.
TEACH_API int64_t seconds_to_frames(double seconds, const std::string& where, double fps = 30);

// Where the library finds its data (models, text encoder, three.js, rig maps): the share/teach
// folder next to the installed library, or $TEACH_DATA_DIR when set, or the source tree of a
// build (docs/INSTALL.md).
TEACH_API std::filesystem::path data_dir();
// The shipped TEACH model, and the shipped model of a method.
TEACH_API std::filesystem::path default_model_path();
TEACH_API std::filesystem::path shipped_model_path(Method method);
// The vocabulary a model file carries (reads its header only); empty where it carries none.
TEACH_API std::vector<VocabularyEntry> model_vocabulary(const std::filesystem::path& model_file);

// The limits of a Session (one-line errors past them); 0 frames: the model's max_total_frames().
struct SessionLimits {
  int64_t max_actions = 10000;
  int64_t max_frames = 0;
};

class Session;

class TEACH_API Model {
 public:
  static Model load(const std::filesystem::path& path = default_model_path(), const LoadOptions& opt = {});

  Method method() const;
  double fps() const;
  int64_t past_frames() const;           // P (0 for TEMOS models)
  int64_t default_slerp_window() const;  // W
  int64_t max_action_frames() const;
  int64_t max_total_frames() const;  // of one sequence (Joint: its positional table)
  const std::filesystem::path& path() const;
  const std::vector<VocabularyEntry>& vocabulary() const;  // model_vocabulary(path())
  // For each prompt its nearest training texts and a verdict (docs/EXPLAIN.md); a one-line
  // error for an empty prompt or a model without a vocabulary.
  std::vector<PromptReport> explain(const std::vector<std::string>& prompts, int threads = 0) const;

  // One-line errors for actions this model cannot generate (empty texts, too short or long).
  void validate(const std::vector<Action>& actions, const GenerateOptions& opt = {}) const;
  // Thread-safe: one Model serves concurrent calls.
  Motion generate(const std::vector<Action>& actions, const GenerateOptions& opt = {}) const;
  // A motion that grows one action at a time (docs/GENERATION.md, "Sessions"): what its appends
  // return, concatenated, is generate() of all its actions with the same options. TEACH and
  // Independent models; a Joint model refuses with a one-line error.
  Session session(const GenerateOptions& opt = {}, const SessionLimits& limits = {}) const;
  // Sentence embeddings of the model's text encoder: texts x sentence_dim() floats.
  std::vector<float> encode_text(const std::vector<std::string>& texts, int threads = 0) const;
  int64_t sentence_dim() const;

  struct Impl;

 private:
  explicit Model(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

// A motion growing one action at a time (Model::session). Frames it returned never change;
// with grounding on, it holds back held_back() frames (grounding's look-ahead) until the next
// append or finish(). One session is used by one thread at a time; one Model serves many.
class TEACH_API Session {
 public:
  Session(Session&&) noexcept;
  Session& operator=(Session&&) noexcept;
  ~Session();

  // Decodes the action; returns the frames that became final (texts and lengths: the parts of
  // the actions they belong to; possibly no frames for a very short first action).
  Motion append(const Action& action);
  // The frames held back; the session then takes no more actions until reset().
  Motion finish();
  Motion motion() const;  // every frame returned so far
  void reset();           // empty again, with the same options and seed

  int64_t actions() const;
  int64_t frames() const;          // returned so far
  int64_t pending_frames() const;  // decoded but held back
  int64_t held_back() const;       // after each append: grounding's look-ahead (frames), or 0
  bool finished() const;

  struct Impl;

 private:
  friend class Model;
  explicit Session(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The default sentence encoder on its own (Universal Sentence Encoder Lite).
class TEACH_API SentenceEncoder {
 public:
  static SentenceEncoder load(const std::filesystem::path& dir = {});
  int64_t dim() const;
  std::vector<float> encode(const std::vector<std::string>& texts, int threads = 0) const;  // texts x dim
  // The token pieces of a text and their ids.
  std::vector<std::pair<std::string, int32_t>> tokens(const std::string& text) const;

  struct Impl;

 private:
  explicit SentenceEncoder(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

// Cosine similarity of two embeddings of n floats.
TEACH_API double similarity(const float* a, const float* b, int64_t n);

// The output formats, by name: the built-ins (Format's values: npz, amass, bvh, glb, html, mp4,
// gif) and any a program registered (the library's format registry, docs/ARCHITECTURE.md).
struct FormatInfo {
  std::string name;          // "npz"
  std::string suffix;        // what its files end with: ".npz", "_amass.npz"
  std::string content_type;  // "application/x-npz"
  bool in_memory = false;    // motion_bytes writes it (all but the videos)
  bool on_web = false;       // the WebAssembly site offers it
};
TEACH_API std::vector<FormatInfo> format_infos();
// Adds an output format to this process: save, motion_bytes, format_names and teach serve offer it; its
// bytes for a motion (written to files atomically). Its name and suffix must be new.
TEACH_API void register_format(const FormatInfo& info,
                               std::function<std::string(const Motion&, const ExportOptions&)> bytes);
// The file a format writes for a base path (base + suffix), the format a file name asks for by
// its suffix, and "npz,bvh" lists in the registry's order (unknown names list the known ones).
TEACH_API std::filesystem::path export_path(const std::filesystem::path& base, const std::string& format);
TEACH_API std::string format_of_path(const std::filesystem::path& path);
TEACH_API std::vector<std::string> parse_formats(const std::vector<std::string>& lists);
// Writes one file in `format`, or in the format its suffix names, atomically.
TEACH_API void save(const Motion& m, const std::filesystem::path& path, const std::string& format,
                    const ExportOptions& opt = {});
TEACH_API void save(const Motion& m, const std::filesystem::path& path, const ExportOptions& opt = {});
// The bytes of a format that is not a video, in memory.
TEACH_API std::string motion_bytes(const Motion& m, const std::string& format, const ExportOptions& opt = {});
inline void save(const Motion& m, const std::filesystem::path& path, Format format, const ExportOptions& opt = {}) {
  save(m, path, name_of(format), opt);
}
// A result .npz written by save / teach generate.
TEACH_API Motion load_motion(const std::filesystem::path& path);

// The process set-up the CLI does once: allocator tuning; returns the default thread count.
TEACH_API int configure_process();
// "teach 0.3.0", the kernels in use, threads: one item per line.
TEACH_API std::string runtime_report();

}  // namespace teach
