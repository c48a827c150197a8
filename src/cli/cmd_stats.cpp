// teach stats: inspect a feature-statistics file, or compute one from motion files.
#include <iomanip>
#include <iostream>

#include "cli/commands.h"
#include "teach/features/normalization.h"
#include "teach/features/rfeats.h"

namespace teach::cli {

Command register_stats(CLI::App& app) {
  auto* sub = app.add_subcommand("stats", "Check and summarize a 135-D feature statistics file (TSV)");
  auto file = std::make_shared<std::string>();
  sub->add_option("FILE", *file, "Statistics TSV (idx, name, mean, std)")->required();
  return {sub, [file] {
            auto norm = features::Normalizer::load_tsv(*file);
            const auto& names = features::feature_names();
            const auto& m = norm.mean();
            const auto& s = norm.std();
            std::cout << "ok: " << features::kFeatureDim << " dimensions in " << *file << "\n";
            std::cout << std::setprecision(6);
            for (int i : {0, 1, 2, 3, 134})
              std::cout << "  " << std::setw(3) << i << " " << std::left << std::setw(32) << names[i] << std::right
                        << " mean " << std::setw(12) << m[i] << "  std " << s[i] << "\n";
            return 0;
          }};
}

}  // namespace teach::cli
