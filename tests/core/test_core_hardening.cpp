// core helpers added for issue 12 (hardening): JSON text that is always valid UTF-8, and
// angles from input reduced in one step.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "core/Json.hpp"
#include "core/Limits.hpp"

using namespace rangenav;

TEST(DumpJson, InvalidUtf8BecomesReplacementCharactersInsteadOfThrowing) {
  nlohmann::json j = {{"error", std::string("bad byte \xff here")}, {"id", std::string("t\xc3")}};
  EXPECT_THROW((void)j.dump(2), nlohmann::json::type_error);  // what plain dump does (type_error.316)
  const std::string text = dumpJson(j);
  EXPECT_NE(text.find("bad byte \xef\xbf\xbd here"), std::string::npos) << text;
  EXPECT_NE(text.find("t\xef\xbf\xbd"), std::string::npos) << text;  // truncated sequence at the end
  const nlohmann::json back = nlohmann::json::parse(text);
  EXPECT_EQ(back["error"], "bad byte \xef\xbf\xbd here");
  // Valid UTF-8 is unchanged, and the layout is dump(2)'s.
  const nlohmann::ordered_json ok = {{"name", "caf\xc3\xa9"}, {"n", 1}};
  EXPECT_EQ(dumpJson(ok), ok.dump(2));
  EXPECT_EQ(dumpJson(ok, -1), ok.dump());
}

TEST(ReduceAngle, KeepsAnglesWithinATurnAndReducesFarOnesExactly) {
  for (double a : {0.0, 1.0, -3.0, kPi, -kPi, 2 * kPi, -2 * kPi}) EXPECT_EQ(reduceAngle(a), a) << a;
  for (double a : {7.0, -7.0, 1e17, -1e17, deg2rad(1e17), 1e300}) {
    const double r = reduceAngle(a);
    EXPECT_LE(std::abs(r), kPi) << a;
    EXPECT_EQ(r, std::remainder(a, 2 * kPi)) << a;
  }
  EXPECT_NEAR(reduceAngle(7.0), 7.0 - 2 * kPi, 1e-15);
}
