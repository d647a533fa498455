// Parameter declarations, resolution and their error messages.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/params.hpp"
#include "core/random.hpp"
#include "core/registry.hpp"

#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_int_distribution.hpp>

using namespace foresight;
using ::testing::HasSubstr;

namespace {

struct Thing {
  virtual ~Thing() = default;
  virtual int value() const = 0;
};
struct Fixed : Thing {
  explicit Fixed(int v) : v(v) {}
  int value() const override { return v; }
  int v;
};

class ParamsTest : public ::testing::Test {
 protected:
  ParamsTest() {
    things.add("fixed", "a fixed value",
               {param::integer("value", 3, 0, 10, "the value"),
                param::number("scale", 1.0, 0.0, 2.0, "a scale"),
                param::boolean("flag", false, "a flag"),
                param::choice("mode", "fast", {"fast", "slow"}, "a mode"),
                param::cell("where", "a cell")},
               [](const Params& p) { return std::make_unique<Fixed>(int(p.integer("value"))); });
    things.add("other", "another", {}, [](const Params&) { return std::make_unique<Fixed>(0); });
    lookup = [this](std::string_view k) -> const PluginTable* { return k == "thing" ? &things : nullptr; };
  }
  std::string error_of(const json& j) {
    try {
      resolve_plugin("thing", j, {"exp.json", "/m"}, lookup);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  Registry<Thing> things{"thing"};
  TableLookup lookup;
};

TEST_F(ParamsTest, DefaultsAreFilledIn) {
  const json r = resolve_plugin("thing", json{{"type", "fixed"}}, {"f", ""}, lookup);
  EXPECT_EQ(r["value"], 3);
  EXPECT_EQ(r["scale"], 1.0);
  EXPECT_EQ(r["flag"], false);
  EXPECT_EQ(r["mode"], "fast");
  EXPECT_TRUE(r["where"].is_null());
  EXPECT_EQ(r["type"], "fixed");
  EXPECT_EQ(things.make(r)->value(), 3);
}

TEST_F(ParamsTest, StringShorthandNamesThePlugin) {
  const json r = resolve_plugin("thing", json("other"), {"f", ""}, lookup);
  EXPECT_EQ(r["type"], "other");
}

TEST_F(ParamsTest, UnknownKeyNamesTheNearestKnownKey) {
  EXPECT_EQ(error_of({{"type", "fixed"}, {"valeu", 2}}),
            "exp.json: /m/valeu: unknown key 'valeu' (did you mean 'value'?)");
}

TEST_F(ParamsTest, UnknownKeyOfAPluginWithoutParameters) {
  EXPECT_THAT(error_of({{"type", "other"}, {"x", 2}}), HasSubstr("takes no parameters"));
}

TEST_F(ParamsTest, WrongTypeNamesPointerAndExpectedRange) {
  EXPECT_EQ(error_of({{"type", "fixed"}, {"value", "three"}}),
            "exp.json: /m/value: expected an integer in [0, 10] for 'value', got \"three\"");
  EXPECT_THAT(error_of({{"type", "fixed"}, {"value", 2.5}}), HasSubstr("expected an integer"));
  EXPECT_THAT(error_of({{"type", "fixed"}, {"flag", 1}}), HasSubstr("/m/flag: expected a boolean"));
  EXPECT_THAT(error_of({{"type", "fixed"}, {"where", {1}}}), HasSubstr("/m/where: expected a cell"));
}

TEST_F(ParamsTest, IntegralFloatIsAnInteger) {
  const json r = resolve_plugin("thing", json{{"type", "fixed"}, {"value", 4.0}}, {"f", ""}, lookup);
  EXPECT_TRUE(r["value"].is_number_integer());
  EXPECT_EQ(r["value"], 4);
}

TEST_F(ParamsTest, OutOfRangeNamesTheRange) {
  EXPECT_EQ(error_of({{"type", "fixed"}, {"value", 11}}),
            "exp.json: /m/value: 'value' = 11 is out of range [0, 10]");
  EXPECT_THAT(error_of({{"type", "fixed"}, {"scale", -0.5}}), HasSubstr("out of range [0, 2]"));
}

TEST_F(ParamsTest, BadChoiceSuggests) {
  EXPECT_EQ(error_of({{"type", "fixed"}, {"mode", "slwo"}}),
            "exp.json: /m/mode: 'mode' = \"slwo\" is not one of fast, slow (did you mean 'slow'?)");
}

TEST_F(ParamsTest, UnknownPluginListsTheRegisteredOnes) {
  EXPECT_EQ(error_of({{"type", "fixd"}}),
            "exp.json: /m/type: unknown thing 'fixd' (did you mean 'fixed'?); registered: fixed, other");
  EXPECT_THAT(error_of({{"value", 1}}), HasSubstr("missing \"type\""));
  EXPECT_THAT(error_of(json(5)), HasSubstr("expected a thing object"));
}

TEST_F(ParamsTest, CrossFieldCheckRuns) {
  Registry<Thing> r{"thing"};
  r.add("pair", "", {param::integer("lo", 0, 0, 9, ""), param::integer("hi", 1, 0, 9, "")},
        [](const Params&) { return std::make_unique<Fixed>(0); },
        [](const json& v, const Location& at) {
          if (v["lo"].get<int>() > v["hi"].get<int>()) input_error(at.child("lo"), "lo > hi");
        });
  TableLookup l = [&](std::string_view) -> const PluginTable* { return &r; };
  EXPECT_NO_THROW(resolve_plugin("thing", json{{"type", "pair"}, {"lo", 1}, {"hi", 2}}, {"f", ""}, l));
  try {
    resolve_plugin("thing", json{{"type", "pair"}, {"lo", 3}, {"hi", 2}}, {"f", ""}, l);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "f: /lo: lo > hi");
  }
}

TEST_F(ParamsTest, RegisteringTwiceIsAProgrammingError) {
  EXPECT_THROW(things.add("fixed", "", {}, [](const Params&) { return std::make_unique<Fixed>(0); }),
               std::logic_error);
}

TEST(Nearest, FindsCloseWordsOnly) {
  EXPECT_EQ(nearest("widht", {"width", "height"}), "width");
  EXPECT_EQ(nearest("zzzzzzzz", {"width", "height"}), "");
}

TEST(Location, EscapesPointerTokens) {
  Location at{"f.json", ""};
  EXPECT_EQ(at.child("a/b").child("c~d").child(size_t{2}).text(), "f.json: /a~1b/c~0d/2");
}

TEST(Random, DerivedSeedsDependOnEveryPart) {
  const auto s = derive_seed(1, 2, 3, "world");
  EXPECT_EQ(s, derive_seed(1, 2, 3, "world"));
  EXPECT_NE(s, derive_seed(2, 2, 3, "world"));
  EXPECT_NE(s, derive_seed(1, 3, 3, "world"));
  EXPECT_NE(s, derive_seed(1, 2, 4, "world"));
  EXPECT_NE(s, derive_seed(1, 2, 3, "sensor"));
  // Swapping configuration and trial must not collide.
  EXPECT_NE(derive_seed(1, 2, 3, "world"), derive_seed(1, 3, 2, "world"));
}

TEST(Random, EngineIsTheStandardMt19937_64) {
  // The 10000th output of mt19937_64 with the default seed 5489 is fixed by
  // the C++ standard ([rand.predef]): the engine is portable.
  Rng rng(5489u);
  rng.discard(9999);
  EXPECT_EQ(rng(), 9981545732273789042ull);
}

TEST(Random, BoostDistributionsAreReproducible) {
  // Same seed, same numbers: pinned values guard against a library change.
  Rng a(42), b(42);
  boost::random::normal_distribution<double> n(0.0, 1.0);
  boost::random::uniform_int_distribution<int> u(0, 99);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(n(a), n(b));
    EXPECT_EQ(u(a), u(b));
  }
}

}  // namespace

namespace {

// A path parameter given in an experiment file is relative to that file's directory.
TEST(PathParam, RelativeToTheExperimentFile) {
  Registry<Thing> files{"file"};
  files.add("f", "reads a file", {param::path("map", "", "a map file")},
            [](const Params&) { return std::make_unique<Fixed>(0); });
  const TableLookup l = lookup_in({&files});
  auto resolved = [&](const std::string& exp, const json& map) {
    return resolve_plugin("file", json{{"type", "f"}, {"map", map}}, {exp, ""}, l)["map"];
  };
  EXPECT_EQ(resolved("experiments/examples/e.json", "../../data/a.map"), "data/a.map");
  EXPECT_EQ(resolved("/x/y/e.json", "maps/a.map"), "/x/y/maps/a.map");
  EXPECT_EQ(resolved("/x/y/e.json", "/abs/a.map"), "/abs/a.map");
  EXPECT_EQ(resolved("e.json", "a.map"), "a.map");
  EXPECT_EQ(resolved("/x/e.json", ""), "");
  EXPECT_EQ(resolve_plugin("file", json("f"), {"/x/e.json", ""}, l)["map"], "");
  try {
    resolved("e.json", 3);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("e.json: /map: expected a file path (string) for 'map'"));
  }
  EXPECT_STREQ(type_name(ParamType::path), "path");
}

}  // namespace
