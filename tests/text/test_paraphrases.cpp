// The paraphrase table (text/paraphrases.h): train and held-out rows, mirrored side words, the
// refusals, and what goes into a dataset.
#include <gtest/gtest.h>

#include "errors.h"
#include "teach/data/vocabulary.h"
#include "teach/text/paraphrases.h"
#include "test_util.h"

using namespace teach;

TEST(Paraphrases, LoadsMirrorsAndRefuses) {
  test::TempDir dir;
  test::write_text(dir / "p.tsv",
                   "# comment\nlabel\tparaphrase\tuse\n"
                   "stand\tstand still\ttrain\nstand\tremain standing\theldout\n"
                   "raise the right arm\tright arm up\ttrain\n"
                   "turn left in place\trotate left\ttrain\nturn right in place\tspin right\ttrain\n");
  const auto t = text::load_paraphrases(dir / "p.tsv");
  EXPECT_EQ(t.train.at("stand"), std::vector<std::string>{"stand still"});
  EXPECT_EQ(t.heldout.at("stand"), std::vector<std::string>{"remain standing"});
  // The left arm's rows come from the right's; a label with rows of its own keeps them.
  EXPECT_EQ(t.train.at("raise the left arm"), std::vector<std::string>{"left arm up"});
  EXPECT_EQ(t.train.at("turn right in place"), std::vector<std::string>{"spin right"});
  for (const auto& [name, body, needle] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"h.tsv", "text\tparaphrase\tuse\n", "the header must be"},
           {"u.tsv", "label\tparaphrase\tuse\nwalk\tstroll\tsometimes\n", "use must be train or heldout"},
           {"e.tsv", "label\tparaphrase\tuse\nwalk\t\ttrain\n", "expected a label"},
           {"b.tsv", "label\tparaphrase\tuse\nwalk\tstroll\ttrain\nrun\tstroll\theldout\n",
            "both a training and a held-out"},
           {"l.tsv", "label\tparaphrase\tuse\nwalk\trun\ttrain\nrun\tsprint\ttrain\n", "is itself a label"},
           {"0.tsv", "", "empty file"}}) {
    test::write_text(dir / name, body);
    test::expect_error_with([&] { text::load_paraphrases(dir / name); }, needle);
  }
}

TEST(Paraphrases, OnlyTrainedLabelsGoIntoTheDataset) {
  test::TempDir dir;
  test::write_text(dir / "p.tsv",
                   "label\tparaphrase\tuse\nstand\tstand still\ttrain\nkick\tkick forward\ttrain\n"
                   "walk\tstroll\theldout\n");
  data::Dataset ds;
  ds.clips = {{"a", "", "x", 0, 100, false}, {"b", "", "x", 100, 100, true}};
  ds.pairs.push_back({0, 0, 30, 30, 60, "walk", "stand", false, data::PairSource::action_change, 1});
  ds.pairs.push_back({1, 0, 30, 30, 60, "kick", "kick", false, data::PairSource::window, 1});  // held out
  const auto j = data::training_paraphrases(text::load_paraphrases(dir / "p.tsv"), ds);
  EXPECT_EQ(j, (nlohmann::json{{"stand", {"stand still"}}}));
  ds.meta["paraphrases"] = j;
  EXPECT_EQ(data::dataset_paraphrases(ds, "ds").at("stand"), std::vector<std::string>{"stand still"});
  ds.meta["paraphrases"] = {{"stand", "stand still"}};
  test::expect_error_with([&] { data::dataset_paraphrases(ds, "ds"); }, "must be a list");
}
