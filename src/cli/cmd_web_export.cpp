// teach web-export DIR: the static site that generates in the browser (teach/web/site.h).
#include <cstdio>

#include "cli/commands.h"
#include "teach/teach.hpp"
#include "teach/web/site.h"

#ifndef TEACH_WASM_DIR
#define TEACH_WASM_DIR ""
#endif

namespace teach::cli {

Command register_web_export(CLI::App& app) {
  auto* sub = app.add_subcommand("web-export",
                                 "Write a static site that generates motions in the browser (WebAssembly): the "
                                 "timeline app, teach.js, teach.wasm, the weights and a README on hosting it");
  auto dir = std::make_shared<std::string>();
  auto model = std::make_shared<std::string>();
  auto text_dir = std::make_shared<std::string>();
  auto wasm_dir = std::make_shared<std::string>(TEACH_WASM_DIR);
  auto precision = std::make_shared<std::string>("compact");
  sub->add_option("DIR", *dir, "Folder to write the site into (created)")->required();
  sub->add_option("--model", *model, "Model file (default: the shipped TEACH model)");
  add_text_encoder_option(sub, text_dir.get());
  sub->add_option("--wasm-dir", *wasm_dir, "Folder with teach.js and teach.wasm (default: the build's)");
  sub->add_option("--precision", *precision,
                  "Weights: compact (default: ~24 MB in all, joints within 1e-3 m of native), f32 (as shipped, "
                  "~35 MB) or f16 (~16 MB, joints off by up to ~1e-2 m)")
      ->check(CLI::IsMember({"f16", "compact", "f32"}));
  return {sub, [=] {
            web::SiteOptions opt;
            opt.model = model->empty() ? default_model_path() : std::filesystem::path(*model);
            opt.text_encoder = *text_dir;
            opt.wasm_dir = *wasm_dir;
            opt.precision = formats::parse_precision(*precision);
            uint64_t total = 0;
            for (const auto& f : web::write_site(*dir, opt)) {
              std::printf("%10llu  %s\n", static_cast<unsigned long long>(f.bytes), f.path.c_str());
              total += f.bytes;
            }
            std::printf("%10llu  total (%s weights) in %s\n", static_cast<unsigned long long>(total),
                        precision->c_str(), dir->c_str());
            return 0;
          }};
}

}  // namespace teach::cli
