/* The C API of libteach: TEACH text-to-motion generation without LibTorch.
 *
 * Versioned (teach_api_version: TEACH_API_VERSION grows by one whenever functions are added;
 * nothing is removed or changed, so a program built against version N runs on N or later),
 * opaque handles, status codes; no C++ exception crosses this
 * boundary: a failed call returns a status other than TEACH_OK and teach_last_error() gives its
 * one-line message (per thread, valid until the thread's next call). Handles are freed with
 * their *_free function; a teach_model may be used by several threads at once.
 *
 *   teach_model* m = NULL;
 *   if (teach_model_load(NULL, NULL, &m) != TEACH_OK) { puts(teach_last_error()); return 1; }
 *   teach_action acts[] = {{"walk", 3.0}, {"wave hello", 2.0}};
 *   teach_generate_options opt;
 *   teach_generate_options_init(&opt);
 *   teach_motion* x = NULL;
 *   if (teach_generate(m, acts, 2, &opt, &x) == TEACH_OK) teach_motion_save(x, "a.glb", TEACH_FORMAT_FROM_EXTENSION);
 *   teach_motion_free(x);
 *   teach_model_free(m);
 */
#ifndef TEACH_H
#define TEACH_H

#include <stddef.h>
#include <stdint.h>

/* The symbols of libteach's public API (the only ones libteach.so exports). */
#if defined(__GNUC__) || defined(__clang__)
#define TEACH_API __attribute__((visibility("default")))
#define TEACH_DEPRECATED(why) __attribute__((deprecated(why)))
#else
#define TEACH_API
#define TEACH_DEPRECATED(why)
#endif

#ifdef __cplusplus
extern "C" {
#endif

#define TEACH_API_VERSION \
  4 /* 2: teach_explain and teach_report_*; 3: teach_generate_options.ground; 4: teach_session_* */

typedef enum teach_status {
  TEACH_OK = 0,
  TEACH_ERROR_INVALID_ARGUMENT = 1, /* a null pointer, a bad enum value, too small a buffer */
  TEACH_ERROR_FAILED = 2,           /* the operation failed: bad input, missing file, ... */
  TEACH_ERROR_OUT_OF_MEMORY = 3
} teach_status;

typedef enum teach_method { TEACH_METHOD_TEACH = 0, TEACH_METHOD_INDEPENDENT = 1, TEACH_METHOD_JOINT = 2 } teach_method;
typedef enum teach_align { TEACH_ALIGN_FULL = 0, TEACH_ALIGN_TRANSLATION = 1, TEACH_ALIGN_NONE = 2 } teach_align;
typedef enum teach_format {
  TEACH_FORMAT_FROM_EXTENSION = -1,
  TEACH_FORMAT_NPZ = 0,
  TEACH_FORMAT_AMASS = 1,
  TEACH_FORMAT_BVH = 2,
  TEACH_FORMAT_GLB = 3,
  TEACH_FORMAT_HTML = 4,
  TEACH_FORMAT_MP4 = 5,
  TEACH_FORMAT_GIF = 6
} teach_format;

/* How close a prompt is to the model's training texts (docs/EXPLAIN.md). */
typedef enum teach_verdict { TEACH_VERDICT_KNOWN = 0, TEACH_VERDICT_NEAR = 1, TEACH_VERDICT_FAR = 2 } teach_verdict;

typedef struct teach_model teach_model;
typedef struct teach_motion teach_motion;
typedef struct teach_report teach_report;
typedef struct teach_session teach_session;

typedef struct teach_action {
  const char* text; /* UTF-8 */
  double seconds;
} teach_action;

/* Fill with teach_generate_options_init before setting fields: it sets struct_size and the
 * defaults (slerp_window -1, align full, ground 1); a struct filled otherwise may leave options
 * off that are on by default. */
typedef struct teach_generate_options {
  uint32_t struct_size; /* sizeof(teach_generate_options), set by teach_generate_options_init */
  int32_t slerp_window; /* frames; 0 disables Slerp; -1: the model's default */
  teach_align align;
  int32_t mean; /* non-zero: decode the mean latent */
  uint64_t seed;
  int32_t threads; /* 0: TEACH_THREADS, else every hardware thread */
  int32_t ground;  /* non-zero (the default): foot grounding (API 3) */
} teach_generate_options;

TEACH_API int teach_api_version(void);
TEACH_API const char* teach_version(void);
TEACH_API const char* teach_last_error(void);
TEACH_API void teach_generate_options_init(teach_generate_options* opt);

/* path NULL: the shipped TEACH model; text_encoder_dir NULL: the default USE-Lite folder. */
TEACH_API teach_status teach_model_load(const char* path, const char* text_encoder_dir, teach_model** out);
TEACH_API void teach_model_free(teach_model* model);
TEACH_API teach_method teach_model_method(const teach_model* model);
TEACH_API double teach_model_fps(const teach_model* model);
TEACH_API int64_t teach_model_sentence_dim(const teach_model* model);

TEACH_API teach_status teach_generate(const teach_model* model, const teach_action* actions, size_t n_actions,
                                      const teach_generate_options* opt, teach_motion** out);
/* Sentence embeddings of n texts into out (n * teach_model_sentence_dim floats, out_len). */
TEACH_API teach_status teach_encode_text(const teach_model* model, const char* const* texts, size_t n, float* out,
                                         size_t out_len);

/* Since API version 2. For each of n prompts, the model's training texts nearest to it (at most
 * 5, most similar first) and a verdict: what `teach explain` prints. Fails for an empty prompt
 * or a model file without a training vocabulary. Free the report with teach_report_free. */
TEACH_API teach_status teach_explain(const teach_model* model, const char* const* prompts, size_t n,
                                     teach_report** out);
TEACH_API void teach_report_free(teach_report* report);
TEACH_API size_t teach_report_count(const teach_report* report); /* prompts */
TEACH_API const char* teach_report_prompt(const teach_report* report, size_t i);
TEACH_API teach_verdict teach_report_verdict(const teach_report* report, size_t i);
/* The line `teach generate` prints on stderr for a far prompt ("note: 'sit down' is far ..."),
 * "" for the others. */
TEACH_API const char* teach_report_note(const teach_report* report, size_t i);
TEACH_API size_t teach_report_nearest_count(const teach_report* report, size_t i);
TEACH_API const char* teach_report_nearest_text(const teach_report* report, size_t i, size_t k);
TEACH_API double teach_report_nearest_similarity(const teach_report* report, size_t i, size_t k); /* cosine */
TEACH_API int64_t teach_report_nearest_pairs(const teach_report* report, size_t i, size_t k);     /* training pairs */
TEACH_API double teach_report_nearest_seconds(const teach_report* report, size_t i, size_t k); /* of training motion */

/* Since API version 4. A motion that grows one action at a time (docs/GENERATION.md, "Sessions"):
 * each append decodes one action and returns (in *out, to free) the frames that became final;
 * frames once returned never change, and what the appends and finish return, concatenated, is
 * teach_generate of all the actions with the same options. With grounding on, the last
 * teach_session_held_back frames wait for the next append or finish. TEACH and Independent
 * models (a Joint model fails to open one). max_actions, max_frames: 0 for the defaults (10000
 * actions, the model's longest sequence). One session is used by one thread at a time; the
 * model may serve many sessions at once, and must outlive them. */
TEACH_API teach_status teach_session_open(const teach_model* model, const teach_generate_options* opt,
                                          int64_t max_actions, int64_t max_frames, teach_session** out);
TEACH_API void teach_session_free(teach_session* session);
TEACH_API teach_status teach_session_append(teach_session* session, const char* text, double seconds,
                                            teach_motion** out);
TEACH_API teach_status teach_session_append_frames(teach_session* session, const char* text, int64_t frames,
                                                   teach_motion** out);
/* The frames held back; then the session takes no more actions until teach_session_reset. */
TEACH_API teach_status teach_session_finish(teach_session* session, teach_motion** out);
TEACH_API teach_status teach_session_motion(const teach_session* session, teach_motion** out); /* all returned */
TEACH_API void teach_session_reset(teach_session* session);
TEACH_API size_t teach_session_action_count(const teach_session* session);
TEACH_API int64_t teach_session_frames(const teach_session* session); /* returned so far */
TEACH_API int64_t teach_session_held_back(const teach_session* session);

TEACH_API void teach_motion_free(teach_motion* motion);
TEACH_API int64_t teach_motion_frames(const teach_motion* motion);
TEACH_API double teach_motion_fps(const teach_motion* motion);
TEACH_API const double* teach_motion_joints(const teach_motion* motion);      /* frames x 22 x 3, metres, Z up */
TEACH_API const double* teach_motion_rotations(const teach_motion* motion);   /* frames x 22 x 3 x 3 */
TEACH_API const double* teach_motion_translation(const teach_motion* motion); /* frames x 3 */
TEACH_API size_t teach_motion_action_count(const teach_motion* motion);
TEACH_API const char* teach_motion_action_text(const teach_motion* motion, size_t i);
TEACH_API int64_t teach_motion_action_frames(const teach_motion* motion, size_t i);
TEACH_API teach_status teach_motion_save(const teach_motion* motion, const char* path, teach_format format);
/* The same by the format's name ("glb", or one a program registered); NULL: from the path's suffix. */
TEACH_API teach_status teach_motion_save_as(const teach_motion* motion, const char* path, const char* format);

#ifdef __cplusplus
}
#endif

#endif /* TEACH_H */
