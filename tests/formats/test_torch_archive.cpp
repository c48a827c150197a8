#include "teach/formats/torch_archive.h"

#include <gtest/gtest.h>

#include <string>

using teach::formats::PickleValue;
using teach::formats::unpickle;

// A list nested `depth` levels deep, built the way a crafted file can do it with a short stack:
// each new list is memoized, appended to the previous one and fetched back from the memo.
TEST(Unpickle, DeepNestingIsFreedWithoutRecursion) {
  const int depth = 300000;     // far deeper than the recursive destruction the stack allows
  std::string p = "\x80\x02]";  // PROTO 2, EMPTY_LIST: the outermost
  p += "]q\x01"
       "ah\x01";  // a list memoized, appended to it, fetched back
  for (int i = 0; i < depth; ++i)
    p += "]q\x02"
         "a0h\x02";  // a new list into the last one; keep the new one
  p += "0.";         // POP it, STOP: the outermost is the result
  auto v = unpickle(p, "deep.pkl");
  ASSERT_EQ(v->kind, PickleValue::Kind::list);
  const PickleValue* x = v.get();
  int n = 0;
  while (!x->items.empty()) x = x->items.front().get(), ++n;
  EXPECT_EQ(n, depth + 1);
  v.reset();  // a stack overflow here before ~PickleValue freed iteratively
}
