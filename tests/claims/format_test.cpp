// The claims file: the paper's file parses, and every malformed form gets a
// "FILE:LINE: KEY: problem" error, all of a file's problems together.
#include <gtest/gtest.h>

#include "claims/claims.h"

namespace {

const std::string kGood = R"(
[[claim]]
id = "c"
text = "t"
paper = "p"
metric = "success"
compare = "less"
a = "A"
b = "B"
)";

// The errors of `text`, or a failure when it parses.
std::vector<std::string> errors_of(const std::string& text) {
  try {
    claims::parse_claims(text, "x.toml");
  } catch (const claims::ClaimsError& e) {
    return e.errors();
  }
  ADD_FAILURE() << "parsed:\n" << text;
  return {};
}

void expect_error(const std::string& text, const std::string& error) {
  const auto errors = errors_of(text);
  ASSERT_EQ(errors.size(), 1u) << (errors.empty() ? "" : errors[0]);
  EXPECT_EQ(errors[0], error);
}

// kGood with the line starting with `key` replaced (or removed when empty).
std::string with(const std::string& key, const std::string& line) {
  std::string s = kGood;
  const size_t at = s.find("\n" + key + " ");
  EXPECT_NE(at, std::string::npos) << key;
  const size_t end = s.find('\n', at + 1);
  s.replace(at + 1, end - at, line.empty() ? "" : line + "\n");
  return s;
}

TEST(Format, TheGoodFileParses) {
  const claims::ClaimsFile f = claims::parse_claims(kGood, "x.toml");
  ASSERT_EQ(f.claims.size(), 1u);
  EXPECT_EQ(f.claims[0].line, 2);
  EXPECT_EQ(f.claims[0].tests[0].compare, claims::Compare::less);
  EXPECT_EQ(f.claims[0].tests[0].a.configurations, std::vector<std::string>{"A"});
  EXPECT_EQ(f.statistics.resamples, claims::Settings{}.resamples);
}

TEST(Format, ThePapersClaimsParse) {
  const claims::ClaimsFile f = claims::load_claims(PERNAV_SOURCE_DIR "/experiments/claims/paper.toml");
  ASSERT_EQ(f.claims.size(), 12u);
  const claims::Claim& gives_way = f.claims.back();
  EXPECT_EQ(gives_way.tests.size(), 2u);
  const claims::Test& f_star = f.claims[2].tests[0];
  ASSERT_TRUE(f_star.a.population.where.has_value());
  EXPECT_EQ(f_star.a.population.where->metric, "t_star");
  EXPECT_FALSE(f_star.higher_is_better);
  EXPECT_TRUE(f_star.b.all);
  EXPECT_TRUE(f.claims[4].tests[0].a.metric.indicator.has_value());
  EXPECT_EQ(f.claims[5].tests[0].b.metric.name, "timeout");
  EXPECT_EQ(f.claims[7].tests[0].a.population.episodes, claims::Episodes::scenario);
  EXPECT_EQ(f.claims[7].tests[0].b.population.episodes, claims::Episodes::random);
}

TEST(Format, SyntaxError) {
  expect_error(kGood + "x = = 1\n", "x.toml:10: (syntax): Error while parsing value: could not determine value type");
}

TEST(Format, MissingKeys) {
  for (const char* key : {"id", "text", "paper", "metric", "compare"}) {
    expect_error(with(key, ""), std::string("x.toml:2: claim[1].") + key + ": missing key");
  }
  expect_error(with("b", ""), "x.toml:2: claim[1].b: missing key");
}

TEST(Format, UnknownKey) {
  expect_error(with("b", "b = \"B\"\ntreshold = 2"),
               "x.toml:10: claim[1].treshold: unknown key (allowed: a, aggregate, also, b, best, better, compare, id, "
               "margin, metric, others, paper, population, set, text, threshold)");
  expect_error("colour = 1\n" + kGood, "x.toml:1: colour: unknown key (allowed: claim, statistics)");
}

TEST(Format, BadValues) {
  expect_error(with("compare", "compare = \"smaller\""),
               "x.toml:7: claim[1].compare: \"smaller\" is not one of \"best_of_set\", \"less\", \"greater\", "
               "\"not_worse\", \"at_least\", \"at_most\", \"smaller_gap\"");
  expect_error(with("metric", "metric = \"speed\""),
               "x.toml:6: claim[1].metric: unknown metric \"speed\" (README: metrics)");
  expect_error(with("metric", "metric = 3"), "x.toml:6: claim[1].metric: expected a string");
  expect_error(with("metric", "metric = \"t_star >= high\""),
               "x.toml:6: claim[1].metric: \"high\" is not a number (expected \"METRIC OP NUMBER\")");
  expect_error(with("text", "text = \"\""), "x.toml:4: claim[1].text: empty string");
  expect_error(with("b", "b = []"), "x.toml:9: claim[1].b: expected a non-empty array of configuration names");
  expect_error(with("b", "b = { config = \"B\", every = [\"C\"] }"),
               "x.toml:9: claim[1].b: needs exactly one of config, every, pool");
  expect_error(with("b", "b = { pool = \"most\" }"), "x.toml:9: claim[1].b.pool: \"most\" is not one of \"all\"");
  expect_error(
      with("b", "b = \"B\"\npopulation = { where = \"t_star\" }"),
      "x.toml:10: claim[1].population.where: \"t_star\" is not a condition \"METRIC OP NUMBER\" (OP: >=, >, <=, <)");
  expect_error(with("b", "b = \"B\"\npopulation = { human_modes = [0] }"),
               "x.toml:10: claim[1].population.human_modes: expected an integer 1-5");
  expect_error(with("b", "b = \"B\"\npopulation = { episodes = \"demo\" }"),
               "x.toml:10: claim[1].population.episodes: \"demo\" is not one of \"all\", \"random\", \"scenario\"");
}

TEST(Format, KeysOfAnotherComparison) {
  expect_error(with("b", "b = \"B\"\nthreshold = 0.5"),
               "x.toml:10: claim[1].threshold: not used by compare = \"less\"");
  const std::string not_worse = with("compare", "compare = \"not_worse\"");
  EXPECT_EQ(errors_of(not_worse), (std::vector<std::string>{"x.toml:2: claim[1].margin: missing key",
                                                            "x.toml:2: claim[1].better: missing key"}));
  const auto errors =
      errors_of(with("b", "b = \"B\"\nmargin = -0.1\nbetter = \"up\"").replace(kGood.find("less") + 0, 4, "not_worse"));
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_EQ(errors[0], "x.toml:10: claim[1].margin: must be >= 0");
  EXPECT_EQ(errors[1], "x.toml:11: claim[1].better: \"up\" is not one of \"higher\", \"lower\"");
}

TEST(Format, StatisticsAndStructure) {
  expect_error("[statistics]\nresamples = 10\n" + kGood,
               "x.toml:2: statistics.resamples: expected an integer in [100, 1000000]");
  expect_error("[statistics]\nconfidence = 1.5\n" + kGood, "x.toml:2: statistics.confidence: must be in (0, 1)");
  expect_error("[statistics]\nseed = -1\n" + kGood, "x.toml:2: statistics.seed: expected a non-negative integer");
  expect_error("[statistics]\n", "x.toml:1: claim: expected one or more [[claim]] tables");
  expect_error(kGood + kGood, "x.toml:12: claim[2].id: duplicate id \"c\"");
  expect_error(kGood + "[[claim.also]]\nmetric = \"success\"\ncompare = \"at_least\"\na = \"A\"\n",
               "x.toml:10: claim[1].also[1].threshold: missing key");
}

TEST(Format, EveryProblemIsReportedTogether) {
  std::string text = with("metric", "metric = \"speed\"");
  text +=
      "\n[[claim]]\nid = \"d\"\ntext = \"t\"\nmetric = \"success\"\ncompare = \"at_most\"\na = \"A\"\nthreshold = "
      "\"x\"\n";
  const auto errors = errors_of(text);
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_EQ(errors[0], "x.toml:6: claim[1].metric: unknown metric \"speed\" (README: metrics)");
  EXPECT_EQ(errors[1], "x.toml:11: claim[2].paper: missing key");
  EXPECT_EQ(errors[2], "x.toml:17: claim[2].threshold: expected a finite number");
}

TEST(Format, UnreadableFile) {
  try {
    claims::load_claims("/nonexistent/claims.toml");
    FAIL();
  } catch (const claims::ClaimsError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/claims.toml:0: (file): cannot be read");
  }
}

}  // namespace

namespace {

// A gap compares two differences: each side names its two configurations in order.
TEST(Format, ASmallerGapSideIsTwoConfigurations) {
  std::string text = with("compare", "compare = \"smaller_gap\"");
  EXPECT_EQ(errors_of(text),
            (std::vector<std::string>{
                "x.toml:8: claim[1].a: compare = \"smaller_gap\" takes two configurations: [FIRST, SECOND]",
                "x.toml:9: claim[1].b: compare = \"smaller_gap\" takes two configurations: [FIRST, SECOND]"}));
  text = with("a", "a = [\"A\", \"A/held_out\"]");
  text = text.replace(text.find("\nb = \"B\""), 8, "\nb = [\"B\", \"B/held_out\"]");
  text = text.replace(text.find("\"less\""), 6, "\"smaller_gap\"");
  const claims::ClaimsFile f = claims::parse_claims(text, "x.toml");
  EXPECT_EQ(f.claims[0].tests[0].compare, claims::Compare::smaller_gap);
  EXPECT_EQ(f.claims[0].tests[0].b.configurations, (std::vector<std::string>{"B", "B/held_out"}));
}

TEST(Format, TheGeneralizationClaimsParse) {
  const claims::ClaimsFile f = claims::load_claims(PERNAV_SOURCE_DIR "/experiments/claims/generalization.toml");
  ASSERT_EQ(f.claims.size(), 4u);
  EXPECT_EQ(f.claims[0].tests[0].compare, claims::Compare::smaller_gap);
}

}  // namespace
