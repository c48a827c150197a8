// teach generate: one continuous motion from a sequence of instructions with durations,
// written as the files the user asks for (npz, AMASS npz, BVH, GLB, HTML viewer, MP4/GIF).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>

#include "cli/commands.h"
#include "teach/teach.hpp"

namespace teach::cli {

namespace {

// The texts the shipped model was trained on (the vocabulary its file carries), for --help.
std::string vocabulary_help() {
  std::vector<VocabularyEntry> texts;
  try {
    texts = model_vocabulary(default_model_path());
  } catch (const Error&) {
    return "";  // no shipped model here (an install without models): the help must still print
  }
  std::string out;
  for (size_t i = 0; i < texts.size() && i < 25; ++i) out += (i ? "; " : "") + texts[i].text;
  return out.empty() ? ""
                     : "\nThe shipped model knows these texts (most data first): " + out +
                           ". Full list: teach explain --vocabulary; how close a prompt is: teach explain PROMPT";
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ",") + n;
  return s;
}

}  // namespace

Command register_generate(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "generate", "Generate a motion from instructions: teach generate \"walk\" 3 \"punch/strike\" 2 \"walk\" 3" +
                      vocabulary_help());
  struct Opts {
    std::vector<std::string> actions, formats = {"npz", "bvh", "glb", "html", "mp4"};
    std::string input, model = default_model_path().string(), out_dir = "out", name = "teach", text_model,
                       align = "full";
    std::optional<int64_t> slerp;
    int64_t samples = 1;
    uint64_t seed = 0;
    int threads = 0;
    bool mean = false, no_ground = false, quiet = false;
    double bvh_scale = 1.0;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("ACTIONS", o->actions, "TEXT SECONDS pairs");
  sub->add_option(
      "--input,-i", o->input,
      "Actions from a file: FlowMDM .json, .csv (text,seconds) or lines 'text # seconds'; - reads standard input");
  sub->add_option("--model,-m", o->model, "Model file (.safetensors) from teach-train")->capture_default_str();
  sub->add_option("--out-dir,-o", o->out_dir, "Folder for the outputs")->capture_default_str();
  sub->add_option("--name", o->name, "Base name of the output files")->capture_default_str();
  // One token per -f (else `-f npz walk 2` takes the actions as formats); -f may repeat.
  sub->add_option("--formats,-f", o->formats, "Comma-separated: " + joined(format_names()))
      ->delimiter(',')
      ->allow_extra_args(false)
      ->capture_default_str();
  sub->add_option("--seed", o->seed, "Seed of the first sample (sample k uses seed + k)")->capture_default_str();
  sub->add_option("--samples", o->samples, "Number of samples")->check(CLI::Range(1, 100))->capture_default_str();
  sub->add_flag("--mean", o->mean, "Decode the mean latent instead of a sample");
  sub->add_flag("--no-ground", o->no_ground, "Skip foot grounding (keep the decoded root height as it is)");
  sub->add_option("--slerp", o->slerp, "Slerp window W in frames (0 disables; default: the model's, 8)");
  sub->add_option("--align", o->align, "Alignment at boundaries: " + joined(align_names()))
      ->check(CLI::IsMember(align_names()))
      ->capture_default_str();
  sub->add_option("--threads", o->threads, "Threads (default: TEACH_THREADS, else every hardware thread)")
      ->check(CLI::Range(1, 1024));
  sub->add_option("--bvh-scale", o->bvh_scale, "BVH units per metre (1 = metres, 100 = centimetres)")
      ->capture_default_str();
  add_text_encoder_option(sub, &o->text_model);
  sub->add_flag("--quiet,-q", o->quiet,
                "Nothing on stderr but errors: no note on prompts far from the model's training texts, no timing");
  return {sub, [o] {
            if (!o->input.empty() && !o->actions.empty())
              throw Error("generate: give actions as arguments or with --input, not both");
            const auto actions = o->input.empty() ? actions_from_args(o->actions) : actions_from_file(o->input);
            const auto formats = parse_formats(o->formats);
            GenerateOptions opt;
            opt.slerp_window = o->slerp.value_or(-1);  // unset: the model's default
            opt.mean = o->mean;
            opt.ground = !o->no_ground;
            opt.align = align_named(o->align);
            opt.threads = o->threads;
            ExportOptions eo;
            eo.bvh_scale = o->bvh_scale;
            eo.video_progress = true;  // MP4/GIF: a progress bar on a terminal only
            if (!(o->bvh_scale > 0 && o->bvh_scale <= 1000)) throw Error("generate: --bvh-scale must be in (0, 1000]");
            if (o->slerp && *o->slerp < 0)
              throw Error("generate: the Slerp window must be 0..120 frames, got " + std::to_string(*o->slerp));
            const auto t0 = std::chrono::steady_clock::now();
            LoadOptions lo;
            lo.text_encoder_dir = o->text_model;
            const auto model = Model::load(o->model, lo);
            model.validate(actions, opt);
            if (!o->quiet && !model.vocabulary().empty()) {
              std::vector<std::string> prompts;  // each distinct text once, in order
              for (const auto& a : actions)
                if (std::find(prompts.begin(), prompts.end(), a.text) == prompts.end()) prompts.push_back(a.text);
              for (const auto& r : model.explain(prompts, o->threads))
                if (r.verdict == Verdict::far) std::fprintf(stderr, "%s\n", far_note(r).c_str());
            }
            std::filesystem::create_directories(o->out_dir);
            for (int64_t k = 0; k < o->samples; ++k) {
              opt.seed = o->seed + uint64_t(k);
              const auto result = model.generate(actions, opt);
              const std::string base = o->name + (o->samples > 1 ? "_sample" + std::to_string(k) : "");
              for (const auto& f : formats) {
                const auto path = export_path(std::filesystem::path(o->out_dir) / base, f);
                save(result, path, f, eo);
                std::printf("wrote %s\n", path.c_str());
              }
            }
            const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            if (!o->quiet)
              std::fprintf(stderr, "generate: %zu actions, %lld sample(s) in %.2f s\n", actions.size(),
                           (long long)o->samples, secs);
            return 0;
          }};
}

}  // namespace teach::cli
