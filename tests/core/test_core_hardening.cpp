// core helpers added for issue 12 (hardening): JSON text that is always valid UTF-8, and
// angles from input reduced in one step.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <string>
#include <tuple>

#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "core/Json.hpp"
#include "core/Limits.hpp"
#include "core/Yaml.hpp"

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

// The strict YAML map (every scene, model, manifest and world file): a key that is itself a list
// or a map is a ConfigError naming the line, not yaml-cpp's TypedBadConversion (found by
// fuzz_pipeline_yaml in the pipeline parser, which iterates keys the same way).
TEST(YamlMap, FinishRefusesKeysThatAreListsOrMaps) {
  for (const auto& [text, line, kind] : {std::tuple<std::string, std::string, std::string>{"a: 1\n? [x, y]\n: 2\n", "f.yaml:2", "list"},
                                         {"a: 1\n? {x: 1}\n: 2\n", "f.yaml:2", "map"},
                                         {"{a: 1, {b: 2}: 3}\n", "f.yaml:1", "map"}}) {
    SCOPED_TRACE(text);
    const YAML::Node root = loadYamlString(text, "f.yaml");
    const YamlMap m(root, "f.yaml");
    EXPECT_EQ(m.getInt("a"), 1);
    try {
      m.finish();
      ADD_FAILURE() << "finish() accepted a key that is a " << kind;
    } catch (const ConfigError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(line + ": expected a key name, found a " + kind, 0), 0u) << msg;
    }
  }
  // Scalar keys read as their text, a null key as "null" (yaml-cpp's reading).
  EXPECT_EQ(yamlKey("f.yaml", YAML::Load("k")), "k");
  EXPECT_EQ(yamlKey("f.yaml", YAML::Load("~")), "null");
}
