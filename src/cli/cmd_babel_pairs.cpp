// teach babel-pairs: the TEACH action pairs of a BABEL json (DEFINITIONS §3), counted. Prints the
// pair statistics as one JSON object on stdout (the keys of teach::data::BabelPairStats, as
// tests/ref/babel_pairs.py prints them). With --amass, sequence lengths are the 30 fps frame
// counts of the AMASS clips found under that root; the others come from BABEL's dur.
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "teach/data/amass.h"
#include "teach/data/babel.h"

namespace teach::cli {

Command register_babel_pairs(CLI::App& app) {
  auto* sub = app.add_subcommand("babel-pairs",
                                 "Extract the TEACH action pairs of a BABEL json and print their counts as JSON");
  struct Opts {
    std::string file, amass;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("FILE", o->file, "BABEL annotation json (TEACH layout, e.g. babel-teach_val.json)")->required();
  sub->add_option("--amass", o->amass, "AMASS root: take sequence lengths from DIR/<feat_p> where it exists")
      ->check(CLI::ExistingDirectory);
  return {sub, [o] {
            const auto babel = data::load_babel(o->file);
            const data::SequenceLengthFn seqlen =
                o->amass.empty() ? data::SequenceLengthFn{} : data::amass_sequence_length(o->amass);
            const auto set = data::babel_pairs(babel, seqlen);
            std::cout << data::stats_to_json(set.stats).dump() << std::endl;
            std::fprintf(stderr, "babel-pairs: %lld of %lld frame-labelled sequences took their length from dur%s\n",
                         static_cast<long long>(set.stats.sequences_length_from_dur),
                         static_cast<long long>(set.stats.sequences_with_frame_labels),
                         o->amass.empty() ? " (no --amass)" : (" (not found under " + o->amass + ")").c_str());
            return 0;
          }};
}

}  // namespace teach::cli
