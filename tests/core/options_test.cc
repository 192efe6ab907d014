#include "core/options.h"

#include "common/mutations.h"
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace gf {
namespace {

struct ExampleOptions {
  int count = 3;
  double scale = 1.5;
  bool verbose = false;
  uint64_t seed = 7;
  std::string output = "out";
  std::vector<std::string> names = {"a", "b"};
  void Register(OptionRegistry* r) {
    r->Add("count", &count, "how many");
    r->Add("scale", &scale, "a factor");
    r->Add("verbose", &verbose, "talk more");
    r->Add("seed", &seed, "random seed");
    r->Add("output", &output, "folder");
    r->Add("names", &names, "comma-separated names");
  }
};

ExampleOptions ParseArgs(std::vector<const char*> args) {
  ExampleOptions options;
  OptionRegistry registry("prog");
  options.Register(&registry);
  args.insert(args.begin(), "prog");
  EXPECT_EQ(registry.Parse(static_cast<int>(args.size()), args.data()),
            OptionRegistry::ParseResult::kRun);
  return options;
}

TEST(OptionRegistry, ParsesEveryType) {
  const ExampleOptions o = ParseArgs({"--count",
                                      "5",
                                      "--scale=0.25",
                                      "--verbose",
                                      "--seed",
                                      "18446744073709551615",
                                      "--output",
                                      "x",
                                      "--names",
                                      "p,q,r"});
  EXPECT_EQ(o.count, 5);
  EXPECT_DOUBLE_EQ(o.scale, 0.25);
  EXPECT_TRUE(o.verbose);
  EXPECT_EQ(o.seed, 18446744073709551615ull);
  EXPECT_EQ(o.output, "x");
  EXPECT_EQ(o.names, (std::vector<std::string>{"p", "q", "r"}));
}

TEST(OptionRegistry, BoolTakesAnOptionalSeparateValue) {
  EXPECT_FALSE(ParseArgs({"--verbose", "false", "--count", "2"}).verbose);
  EXPECT_TRUE(ParseArgs({"--verbose", "1"}).verbose);
  const ExampleOptions o = ParseArgs({"--verbose", "--count", "3"});
  EXPECT_TRUE(o.verbose);
  EXPECT_EQ(o.count, 3);
}

TEST(OptionRegistry, RejectsBadInputNamingTheOption) {
  ExampleOptions options;
  OptionRegistry registry("prog");
  options.Register(&registry);
  const auto expect_error = [&](std::vector<const char*> args, const std::string& needle) {
    args.insert(args.begin(), "prog");
    try {
      registry.Parse(static_cast<int>(args.size()), args.data());
      ADD_FAILURE() << "no error for " << needle;
    } catch (const OptionError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error({"--count", "many"}, "count");
  expect_error({"--count", "3.5"}, "count");
  expect_error({"--scale", "nan"}, "scale");
  expect_error({"--seed", "-1"}, "seed");
  expect_error({"--colour", "red"}, "colour");
  expect_error({"--count"}, "count");
  expect_error({"stray"}, "stray");
  expect_error({"--verbose=maybe"}, "verbose");
}

TEST(OptionRegistry, ConfigFileThenCommandLineAndJsonRoundTrip) {
  const std::string dir = ::testing::TempDir() + "/options_test";
  std::filesystem::create_directories(dir);
  const std::string config = dir + "/c.json";
  std::ofstream(config) << R"({"count": 9, "scale": 2.5, "names": ["x"], "verbose": true})";
  const ExampleOptions o = ParseArgs({"--count", "4", "--config", config.c_str()});
  EXPECT_EQ(o.count, 4);  // the command line wins wherever it stands
  EXPECT_DOUBLE_EQ(o.scale, 2.5);
  EXPECT_TRUE(o.verbose);
  EXPECT_EQ(o.names, std::vector<std::string>{"x"});
  // The saved options load back to the same values.
  const std::string saved = dir + "/saved.json";
  std::ofstream(saved) << OptionsToJson(o);
  const ExampleOptions again = ParseArgs({"--config", saved.c_str()});
  EXPECT_EQ(OptionsToJson(again), OptionsToJson(o));
  std::ofstream(config) << R"({"cuont": 9})";
  ExampleOptions options;
  OptionRegistry registry("prog");
  options.Register(&registry);
  EXPECT_THROW(registry.LoadJsonFile(config), OptionError);
}

TEST(OptionRegistry, HelpListsEveryOptionWithDefault) {
  ExampleOptions options;
  OptionRegistry registry("prog", "Does things.");
  options.Register(&registry);
  const std::string help = registry.Help();
  EXPECT_NE(help.find("--count [3]"), std::string::npos) << help;
  EXPECT_NE(help.find("--names [a,b]"), std::string::npos);
  const char* args[] = {"prog", "--help"};
  EXPECT_EQ(registry.Parse(2, args), OptionRegistry::ParseResult::kHelp);
}

// Mutated option files (issue 19): a stage's --config JSON cut short, bits flipped, numbers made
// huge, negative, non-finite or non-numeric; each parses or gives an error naming the file.
TEST(OptionRegistry, MutatedConfigFilesParseOrNameTheFile) {
  const std::string dir = ::testing::TempDir() + "/options_mutations";
  std::filesystem::create_directories(dir);
  {
    ExampleOptions options;
    OptionRegistry registry("prog");
    options.Register(&registry);
    std::ofstream(dir + "/seed.json") << registry.ToJsonString();
  }
  const testing::MutationTally tally = testing::RunMutations(
      dir + "/seed.json", dir + "/mutated.json", 300, [](const std::string& p) {
        ExampleOptions options;
        OptionRegistry registry("prog");
        options.Register(&registry);
        registry.LoadJsonFile(p);
      });
  EXPECT_GT(tally.refused, 30);
  EXPECT_GT(tally.accepted, 10);
}

}  // namespace
}  // namespace gf
