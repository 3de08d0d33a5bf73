#include "cogmap/config/reader.h"
#include "cogmap/config/shipped.h"

#include <gtest/gtest.h>

#include <fstream>

namespace cogmap::config {
namespace {

struct Inner {
  double s = 20.0;  ///< spacing
};
void ReadOptions(Reader& r, Inner* o) { r.Get("S", &o->s, 1.0, 1000.0); }

struct Options {
  int n = 3;                       ///< count
  double tau = 0.01;               ///< time constant
  bool enabled = true;             ///< switch
  std::string mode = "a";          ///< mode
  std::vector<double> gains{1.0};  ///< gains
  Inner inner;                     ///< nested
  std::vector<Inner> modules;      ///< list
};
void ReadOptions(Reader& r, Options* o) {
  r.Get("n", &o->n, 1, 100);
  r.Get("tau", &o->tau, 1e-6, 1.0);
  r.Get("enabled", &o->enabled);
  r.GetChoice("mode", &o->mode, {"a", "b"});
  r.Get("gains", &o->gains);
  Reader inner = r.Child("inner");
  ReadOptions(inner, &o->inner);
  for (auto& m : r.Sequence("modules")) {
    Inner i;
    ReadOptions(m, &i);
    o->modules.push_back(i);
  }
}

TEST(Config, DefaultsAndValues) {
  auto o = ParseString<Options>("n: 5\ninner: {S: 28}\nmodules: [{S: 1.5}, {}]\ngains: [1, 2]\n");
  EXPECT_EQ(o.n, 5);
  EXPECT_DOUBLE_EQ(o.tau, 0.01);
  EXPECT_DOUBLE_EQ(o.inner.s, 28.0);
  ASSERT_EQ(o.modules.size(), 2u);
  EXPECT_DOUBLE_EQ(o.modules[0].s, 1.5);
  EXPECT_DOUBLE_EQ(o.modules[1].s, 20.0);
  EXPECT_EQ(o.gains.size(), 2u);
}

std::vector<Issue> IssuesOf(const std::string& yaml) {
  try {
    ParseString<Options>(yaml);
  } catch (const ConfigError& e) {
    return e.issues();
  }
  return {};
}

TEST(Config, UnsetListsTheOptionsAFileLeavesToDefaults) {
  Reader r = Reader::FromString("n: 5\ninner: {S: 28}\nmodules: [{S: 1.5}, {}]\ngains: [1, 2]\n");
  Options o;
  ReadOptions(r, &o);
  r.Check();
  EXPECT_EQ(r.Unset(), (std::vector<std::string>{"enabled", "mode", "modules[1].S", "tau"}));
  Reader full = Reader::FromString(
      "n: 5\ntau: 0.1\nenabled: false\nmode: b\ngains: [1]\ninner: {S: 2}\nmodules: []\n");
  ReadOptions(full, &o);
  EXPECT_TRUE(full.Unset().empty());
}

TEST(Config, DifferingListsTheOptionsAFileSetsAwayFromTheirDefaults) {
  Reader r = Reader::FromString(
      "n: 3\ntau: 0.02\nenabled: true\nmode: b\ngains: [1.0]\ninner: {S: 20}\n"
      "modules: [{S: 20}, {S: 7}]\n");
  Options o;
  ReadOptions(r, &o);
  r.Check();
  EXPECT_EQ(r.Differing(), (std::vector<std::string>{"mode", "modules[1].S", "tau"}));
  Reader same = Reader::FromString("n: 3\ntau: 0.01\nmode: a\ngains: [1]\ninner: {S: 20.0}\n");
  Options fresh;
  ReadOptions(same, &fresh);
  EXPECT_TRUE(same.Differing().empty());
}

TEST(Config, UnknownKeyNamesLineAndKey) {
  auto issues = IssuesOf("n: 5\ninner:\n  S: 3\n  typo: 1\n");
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "inner.typo");
  EXPECT_EQ(issues[0].line, 4);
  EXPECT_EQ(issues[0].message, "unknown key");
}

TEST(Config, WrongType) {
  auto issues = IssuesOf("n: 2.5\nenabled: maybe\n");
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_EQ(issues[0].key, "n");
  EXPECT_EQ(issues[1].key, "enabled");
}

TEST(Config, OutOfRange) {
  auto issues = IssuesOf("tau: 5\n");
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_NE(issues[0].message.find("out of range"), std::string::npos);
}

TEST(Config, NonFiniteNumbersAreErrors) {
  // NaN compares false with both range ends, so a range test written as v < lo || v > hi let it in.
  for (const char* yaml : {"tau: .nan\n", "tau: .inf\n", "gains: [1, -.inf]\n"}) {
    auto issues = IssuesOf(yaml);
    ASSERT_EQ(issues.size(), 1u) << yaml;
    EXPECT_NE(issues[0].message.find("finite"), std::string::npos) << issues[0].message;
  }
}

TEST(Config, EmptyFileIsAnError) {
  for (const char* text : {"", "\n# only a comment\n"}) {
    const std::string path = ::testing::TempDir() + "/empty.yaml";
    std::ofstream(path) << text;
    try {
      ParseSection<Options>(path, "hd");
      FAIL() << "accepted: '" << text << "'";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("empty.yaml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
    }
  }
}

TEST(Config, BadChoice) {
  auto issues = IssuesOf("mode: c\n");
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "mode");
}

TEST(Config, AllErrorsAtOnce) {
  auto issues = IssuesOf("n: 0\ntau: x\nfoo: 1\nmodules: [{S: -1}]\n");
  EXPECT_EQ(issues.size(), 4u);
}

TEST(Config, InvalidYamlAndMissingFile) {
  EXPECT_THROW(Reader::FromString("a: [1, 2"), ConfigError);
  try {
    Reader::FromFile("/nonexistent/x.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.yaml"), std::string::npos);
  }
}

}  // namespace
}  // namespace cogmap::config

namespace cogmap::config {
namespace {
TEST(Config, SectionOfSystemFile) {
  const std::string path = ::testing::TempDir() + "/system.yaml";
  {
    std::ofstream out(path);
    out << "hd:\n  n: 7\ngrid:\n  anything: 1\n";
  }
  auto o = ParseSection<Options>(path, "hd");
  EXPECT_EQ(o.n, 7);
  {
    std::ofstream out(path);
    out << "hd:\n  n: 7\ngirdd:\n  x: 1\n";
  }
  EXPECT_THROW(ParseSection<Options>(path, "hd"), ConfigError);
}
}  // namespace
}  // namespace cogmap::config

namespace cogmap::config {
namespace {
enum class Colour { kRed, kDeepBlue };
const EnumNames<Colour> kColours = {{"red", Colour::kRed}, {"deep_blue", Colour::kDeepBlue}};

TEST(Config, GetEnumMapsSpellingsOnce) {
  Reader r = Reader::FromString("colour: deep_blue\n");
  Colour c = Colour::kRed;
  r.GetEnum("colour", &c, kColours);
  r.Check();
  EXPECT_EQ(c, Colour::kDeepBlue);
  EXPECT_EQ(NameOf(c, kColours), "deep_blue");
  EXPECT_EQ(ValueOf("red", kColours), Colour::kRed);
  EXPECT_FALSE(ValueOf("green", kColours));

  Reader absent = Reader::Empty();
  Colour d = Colour::kDeepBlue;
  absent.GetEnum("colour", &d, kColours);
  EXPECT_EQ(d, Colour::kDeepBlue);  // the default stays
  EXPECT_EQ(absent.Unset(), std::vector<std::string>{"colour"});
}

TEST(Config, GetEnumNamesTheKeyAndTheSpellings) {
  Reader r = Reader::FromString("colour: green\n");
  Colour c = Colour::kRed;
  r.GetEnum("colour", &c, kColours);
  EXPECT_EQ(c, Colour::kRed);
  try {
    r.Check();
    FAIL();
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("colour"), std::string::npos) << what;
    EXPECT_NE(what.find("red, deep_blue"), std::string::npos) << what;
  }
}

// Tools without --config (cogmap run, cogmap-expmap-replay) read the shipped config beside the
// build: this test binary lives in build/tests, two levels below the source tree's config/.
TEST(Config, ShippedSystemConfigIsFoundBesideTheBuild) {
  const std::string path = ShippedSystemConfig();
  ASSERT_FALSE(path.empty());
  EXPECT_EQ(path.substr(path.size() - std::string("config/default.yaml").size()),
            "config/default.yaml");
  EXPECT_TRUE(std::ifstream(path).good()) << path;
}
}  // namespace
}  // namespace cogmap::config
