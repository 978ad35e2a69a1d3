// Shared<T> and SharedList<T>: copies share storage; mutate() copies only while shared.
#include <gtest/gtest.h>

#include <string>

#include "core/Shared.hpp"

using namespace rangenav;

TEST(Shared, CopiesShareAndMutateCopiesOnlyWhileShared) {
  Shared<std::string> a;
  EXPECT_FALSE(a);
  a = std::string("range image");
  Shared<std::string> b = a;
  EXPECT_TRUE(b.sharesWith(a));
  EXPECT_EQ(&*a, &*b);
  b.mutate() += " (median)";  // shared: b gets its own copy, a is unchanged
  EXPECT_FALSE(b.sharesWith(a));
  EXPECT_EQ(*a, "range image");
  EXPECT_EQ(*b, "range image (median)");
  const std::string* before = &*b;
  b.mutate() += "!";  // not shared any more: changed in place
  EXPECT_EQ(&*b, before);
  EXPECT_EQ(*b, "range image (median)!");
  b.reset();
  EXPECT_FALSE(b.has_value());
  EXPECT_EQ(*a, "range image");
}

TEST(SharedList, ReadsLikeAVectorAndSharesOnCopy) {
  SharedList<int> l;
  EXPECT_TRUE(l.empty());
  EXPECT_EQ(l.begin(), l.end());
  l = std::vector<int>{3, 1, 2};
  const SharedList<int> m = l;
  EXPECT_TRUE(m.sharesWith(l));
  ASSERT_EQ(m.size(), 3u);
  int sum = 0;
  for (int v : m) sum += v;
  EXPECT_EQ(sum, 6);
  EXPECT_EQ(m[1], 1);
  l.clear();
  EXPECT_TRUE(l.empty());
  EXPECT_EQ(m.size(), 3u);  // the other holder keeps its list
}
