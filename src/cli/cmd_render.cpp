// teach render: a saved result npz (from teach generate) as a video (MP4/GIF) or the HTML viewer.
#include <chrono>
#include <cstdio>

#include "cli/commands.h"
#include "teach/teach.hpp"

namespace teach::cli {

Command register_render(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "render", "Render a result .npz as a video (.mp4, .gif) or a self-contained HTML viewer (.html)");
  struct Opts {
    std::string file, out;
    int width = 640, height = 480;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("FILE", o->file, "Result .npz written by teach generate (rots, transl, joints, texts, lengths, fps)")
      ->required();
  sub->add_option("--out,-o", o->out, "Output .mp4, .gif or .html (default: FILE with .mp4)");
  sub->add_option("--width", o->width, "Video width in pixels (even)")->capture_default_str();
  sub->add_option("--height", o->height, "Video height in pixels (even)")->capture_default_str();
  return {sub, [o] {
            const auto t0 = std::chrono::steady_clock::now();
            std::filesystem::path out = o->out.empty() ? std::filesystem::path(o->file).replace_extension(".mp4")
                                                       : std::filesystem::path(o->out);
            std::string ext = out.extension().string();
            for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
            if (ext != ".mp4" && ext != ".gif" && ext != ".html")
              throw Error("render: " + out.string() + ": the output must end in .mp4, .gif or .html");
            const auto m = load_motion(o->file);
            ExportOptions opt;
            opt.video_width = o->width;
            opt.video_height = o->height;
            opt.video_progress = true;  // on a terminal only
            save(m, out, opt);
            const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            std::printf("wrote %s\n", out.c_str());
            std::fprintf(stderr, "render: %lld frames (%.2f s of motion, %zu actions) in %.2f s\n",
                         static_cast<long long>(m.frames), double(m.frames) / m.fps, m.texts.size(), secs);
            return 0;
          }};
}

}  // namespace teach::cli
