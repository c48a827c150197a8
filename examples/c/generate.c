/* A C program on libteach's C API: load a model, generate three actions, read the joints,
 * save a BVH and an npz, compare two sentence embeddings, ask the model which prompts it knows,
 * and show an error message.
 * Usage: teach_c_example [MODEL.safetensors] [OUT_DIR] */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "teach/teach.h"

static int check(teach_status s, const char* what) {
  if (s != TEACH_OK) fprintf(stderr, "%s failed (%d): %s\n", what, (int)s, teach_last_error());
  return s == TEACH_OK;
}

int main(int argc, char** argv) {
  const char* model_path = argc > 1 ? argv[1] : NULL;
  const char* out_dir = argc > 2 ? argv[2] : "/tmp";
  printf("teach %s, C API %d\n", teach_version(), teach_api_version());

  teach_model* model = NULL;
  if (!check(teach_model_load(model_path, NULL, &model), "teach_model_load")) return 1;
  printf("model: method %d, %.0f fps\n", (int)teach_model_method(model), teach_model_fps(model));

  teach_action actions[] = {{"walk", 3.0}, {"punch/strike", 2.0}, {"walk", 3.0}};
  teach_generate_options opt;
  teach_generate_options_init(&opt);
  opt.seed = 7;
  teach_motion* motion = NULL;
  if (!check(teach_generate(model, actions, 3, &opt, &motion), "teach_generate")) return 1;
  const int64_t T = teach_motion_frames(motion);
  const double* j = teach_motion_joints(motion);
  printf("motion: %lld frames at %.0f fps, %zu actions\n", (long long)T, teach_motion_fps(motion),
         teach_motion_action_count(motion));
  for (size_t i = 0; i < teach_motion_action_count(motion); ++i)
    printf("  action %zu: \"%s\", %lld frames\n", i + 1, teach_motion_action_text(motion, i),
           (long long)teach_motion_action_frames(motion, i));
  printf("head (joint 15) at frame 0: %.3f %.3f %.3f m; at the last frame: %.3f %.3f %.3f m\n", j[15 * 3],
         j[15 * 3 + 1], j[15 * 3 + 2], j[((T - 1) * 22 + 15) * 3], j[((T - 1) * 22 + 15) * 3 + 1],
         j[((T - 1) * 22 + 15) * 3 + 2]);
  if (T != 240) return fprintf(stderr, "expected 240 frames\n"), 1;

  /* Foot grounding (on by default) puts the lowest joint on the floor (z = 0) where the body
   * touches it; ground = 0 keeps the root height the decoder gave. */
  teach_generate_options raw = opt;
  raw.ground = 0;
  teach_motion* ungrounded = NULL;
  if (!check(teach_generate(model, actions, 3, &raw, &ungrounded), "teach_generate (ground = 0)")) return 1;
  double low[2] = {1e9, 1e9}, diff = 0;
  const double* ju = teach_motion_joints(ungrounded);
  for (int64_t i = 0; i < T * 22; ++i) {
    if (j[i * 3 + 2] < low[0]) low[0] = j[i * 3 + 2];
    if (ju[i * 3 + 2] < low[1]) low[1] = ju[i * 3 + 2];
    diff = fmax(diff, fabs(j[i * 3 + 2] - ju[i * 3 + 2]));
  }
  printf("lowest joint: %.4f m grounded, %.4f m with ground = 0 (heights differ by up to %.3f m)\n", low[0], low[1],
         diff);
  if (low[0] < -1e-6 || diff == 0) return fprintf(stderr, "grounding did not ground\n"), 1;
  teach_motion_free(ungrounded);

  char path[1024];
  snprintf(path, sizeof path, "%s/teach_c_example.bvh", out_dir);
  if (!check(teach_motion_save(motion, path, TEACH_FORMAT_FROM_EXTENSION), "teach_motion_save bvh")) return 1;
  printf("wrote %s\n", path);
  snprintf(path, sizeof path, "%s/teach_c_example.npz", out_dir);
  if (!check(teach_motion_save(motion, path, TEACH_FORMAT_NPZ), "teach_motion_save npz")) return 1;
  printf("wrote %s\n", path);

  const char* texts[] = {"walk forward", "a person walks"};
  float emb[2 * 512];
  const int64_t d = teach_model_sentence_dim(model);
  if (d != 512 || !check(teach_encode_text(model, texts, 2, emb, 2 * 512), "teach_encode_text")) return 1;
  double ab = 0, aa = 0, bb = 0;
  for (int64_t i = 0; i < d; ++i) ab += emb[i] * emb[d + i], aa += emb[i] * emb[i], bb += emb[d + i] * emb[d + i];
  printf("similarity(\"%s\", \"%s\") = %.4f\n", texts[0], texts[1], ab / sqrt(aa * bb));

  /* What the model knows about prompts: the nearest training texts and a verdict. */
  const char* prompts[] = {"walk", "sit down"};
  teach_report* report = NULL;
  if (!check(teach_explain(model, prompts, 2, &report), "teach_explain")) return 1;
  for (size_t i = 0; i < teach_report_count(report); ++i) {
    static const char* verdicts[] = {"known", "near", "far"};
    printf("'%s': %s, nearest '%s' (%.2f, %lld training pairs)\n", teach_report_prompt(report, i),
           verdicts[teach_report_verdict(report, i)], teach_report_nearest_text(report, i, 0),
           teach_report_nearest_similarity(report, i, 0), (long long)teach_report_nearest_pairs(report, i, 0));
    if (teach_report_verdict(report, i) == TEACH_VERDICT_FAR) printf("%s\n", teach_report_note(report, i));
  }
  if (teach_report_verdict(report, 0) != TEACH_VERDICT_KNOWN) return fprintf(stderr, "'walk' should be known\n"), 1;
  teach_report_free(report);

  /* Errors come back as a status and a one-line message, never as a crash. */
  teach_action bad[] = {{"", 2.0}};
  teach_motion* none = NULL;
  const teach_status s = teach_generate(model, bad, 1, &opt, &none);
  printf("empty text: status %d, \"%s\"\n", (int)s, teach_last_error());
  if (s != TEACH_ERROR_FAILED || none != NULL || strlen(teach_last_error()) == 0) return 1;

  teach_motion_free(motion);
  teach_model_free(model);
  printf("c example: ok\n");
  return 0;
}
