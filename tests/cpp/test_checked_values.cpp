// The reader of tests/data/checked_values.toml: what it accepts, that it refuses anything
// outside its TOML subset and every value the file does not hold, and that the data file
// itself parses.
#include "checked_values.hpp"
#include "test_helpers.hpp"

#include <stdexcept>

using auvtrack_test::CheckedValues;
using auvtrack_test::contains;

namespace {

/// Expects parse(text) to throw a runtime_error whose message contains `what`.
::testing::AssertionResult rejects(const std::string& text, const std::string& what) {
  try {
    CheckedValues::parse(text, "input.toml");
  } catch (const std::runtime_error& e) {
    if (contains(e.what(), what) && contains(e.what(), "input.toml"))
      return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "message '" << e.what() << "' lacks '" << what << "'";
  }
  return ::testing::AssertionFailure() << "accepted: " << text;
}

}  // namespace

TEST(CheckedValues, ReadsNumbersArraysAndComments) {
  const CheckedValues v = CheckedValues::parse(
      "# heading comment\n"
      "\n"
      "[first]   # a table\n"
      "a = 0.1            # m/s\n"
      "b = -1.5e3\n"
      "c = 42\n"
      "  d=1e-9\n"
      "e = [1.5, -2.0, 3.25e-4, 0, 0, 0]\n"
      "[second]\n"
      "a = [2.5,]\n",
      "input.toml");
  EXPECT_EQ(v.number("first", "a"), 0.1);
  EXPECT_EQ(v.number("first", "b"), -1500.0);
  EXPECT_EQ(v.number("first", "c"), 42.0);
  EXPECT_EQ(v.number("first", "d"), 1e-9);
  EXPECT_EQ(v.numbers("first", "e"), (std::vector<double>{1.5, -2.0, 3.25e-4, 0.0, 0.0, 0.0}));
  EXPECT_EQ(v.numbers("second", "a"), std::vector<double>{2.5});
}

TEST(CheckedValues, RejectsMalformedInput) {
  EXPECT_TRUE(rejects("a = 1\n", "key outside a [table]"));
  EXPECT_TRUE(rejects("[t\na = 1\n", "without ']'"));
  EXPECT_TRUE(rejects("[t.u]\n", "bad table name"));
  EXPECT_TRUE(rejects("[t]\n[t]\n", "given twice"));
  EXPECT_TRUE(rejects("[t]\na = 1\na = 2\n", "given twice"));
  EXPECT_TRUE(rejects("[t]\na 1\n", "expected 'key = value'"));
  EXPECT_TRUE(rejects("[t]\n\"a\" = 1\n", "bad key"));
  EXPECT_TRUE(rejects("[t]\na =\n", "not a number"));
  EXPECT_TRUE(rejects("[t]\na = \"1.0\"\n", "not a number"));
  EXPECT_TRUE(rejects("[t]\na = 1.0 m\n", "not a number"));
  EXPECT_TRUE(rejects("[t]\na = .5\n", "not a number"));
  EXPECT_TRUE(rejects("[t]\na = 1_000\n", "not a number"));
  EXPECT_TRUE(rejects("[t]\na = nan\n", "not a number"));
  EXPECT_TRUE(rejects("[t]\na = [1, 2\n", "array without ']'"));
  EXPECT_TRUE(rejects("[t]\na = [1,, 2]\n", "not a number"));
  EXPECT_TRUE(rejects("[t]\na = []\n", "empty array"));
  // the line number of the offending line
  EXPECT_TRUE(rejects("[t]\na = 1\n\nb = x\n", "input.toml:4"));
}

TEST(CheckedValues, RejectsMissingTablesKeysAndWrongShapes) {
  const CheckedValues v = CheckedValues::parse("[t]\na = 1\nb = [1, 2]\n", "input.toml");
  auto message = [&](auto&& f) {
    try {
      f();
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("nothing thrown");
  };
  EXPECT_TRUE(contains(message([&] { v.number("u", "a"); }), "no table [u]"));
  EXPECT_TRUE(contains(message([&] { v.number("t", "c"); }), "no key 'c' in [t]"));
  EXPECT_TRUE(contains(message([&] { v.numbers("t", "c"); }), "no key 'c' in [t]"));
  EXPECT_TRUE(contains(message([&] { v.number("t", "b"); }), "is an array"));
  EXPECT_TRUE(contains(message([&] { v.numbers("t", "a"); }), "is a number"));
}

TEST(CheckedValues, TheDataFileParses) {
  // One value of every table the tests read; the ones with exact values pin the units.
  EXPECT_EQ(auvtrack_test::checked("paper_circle", "v_P"), 0.1);
  EXPECT_EQ(auvtrack_test::checked_vector("paper_scenario", "initial_error").size(), 3u);
  EXPECT_EQ(auvtrack_test::checked_vector("paper_scenario", "initial_state").size(), 6u);
  EXPECT_EQ(auvtrack_test::checked("paper_scenario", "t_end"), 2 * M_PI / 0.01);
  const std::pair<const char*, const char*> some[] = {{"paper_literal", "position_error_abs_tol"},
                                                      {"on_reference", "horizon"},
                                                      {"formulations", "circle_rel_tol"},
                                                      {"paper_printed", "F_rR"}};
  for (const auto& [table, key] : some)
    EXPECT_NO_THROW(auvtrack_test::checked(table, key)) << table << " " << key;
}
