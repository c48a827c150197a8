// The training vocabulary of a dataset (teach/data/vocabulary.h): counted from the training
// split only, a pair once per distinct text, texts without a training pair left out.
#include "teach/data/vocabulary.h"

#include <gtest/gtest.h>

using namespace teach;

TEST(TrainingVocabulary, CountsTheTrainingSplit) {
  data::Dataset ds;
  ds.fps = 10;
  ds.clips = {{"c0", "walk", "", 0, 100, false},
              {"c1", "jump", "", 100, 50, false},
              {"c2", "walk", "", 150, 40, true},
              {"c3", "run", "", 190, 8, false}};
  ds.segments = {{0, 0, 60, "walk"}, {0, 60, 100, "jump"}, {1, 0, 50, "jump"}, {2, 0, 40, "walk"}, {3, 0, 8, "run"}};
  ds.pairs = {{0, 0, 30, 30, 60, "walk", "walk", false},   // one text: counts once
              {0, 30, 60, 60, 90, "walk", "jump", false},  // two texts: once each
              {1, 0, 20, 20, 40, "jump", "jump", false},
              {2, 0, 20, 20, 40, "walk", "walk", false}};  // validation clip: not counted
  const auto v = data::training_vocabulary(ds);
  ASSERT_EQ(v.size(), 2u);                                          // "run" has no pair
  EXPECT_EQ(v[0], (formats::VocabularyEntry{"jump", 2, 9.0, ""}));  // 40 + 50 frames of training clips
  EXPECT_EQ(v[1], (formats::VocabularyEntry{"walk", 2, 6.0, ""}));  // the validation clip's 4 s left out
}
