// The README and docs/ kept true to the code: the topic table is what `mnemo topics --contract`
// prints, the results table what `mnemo bench results` makes of the benches' JSON, every path and
// link named exists, every `mnemo` command named parses with its flags, and the README stays one
// screen.
#include <dirent.h>
#include <sys/stat.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "dds/topics.h"
#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream buf;
  buf << in.rdbuf();
  return buf.str();
}

bool Exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

using test::Joined;

// Relative to the source root: README.md, CHANGELOG.md and every docs/**/*.md.
std::vector<std::string> Pages() {
  std::vector<std::string> out = {"README.md", "CHANGELOG.md"};
  std::vector<std::string> dirs = {"docs"};
  while (!dirs.empty()) {
    const std::string dir = dirs.back();
    dirs.pop_back();
    DIR* d = opendir(test::SourcePath(dir).c_str());
    if (!d) continue;
    while (dirent* e = readdir(d)) {
      const std::string name = e->d_name;
      if (name == "." || name == "..") continue;
      const std::string rel = dir + "/" + name;
      struct stat st {};
      if (::stat(test::SourcePath(rel).c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
        dirs.push_back(rel);
      } else if (name.size() > 3 && name.substr(name.size() - 3) == ".md") {
        out.push_back(rel);
      }
    }
    closedir(d);
  }
  return out;
}

// The text between `<!-- name:begin -->\n` and `<!-- name:end -->`; empty when the markers are missing.
std::string Block(const std::string& text, const std::string& name) {
  const std::string begin = "<!-- " + name + ":begin -->\n", end = "<!-- " + name + ":end -->";
  const size_t a = text.find(begin);
  if (a == std::string::npos) return "";
  const size_t b = text.find(end, a);
  if (b == std::string::npos) return "";
  return text.substr(a + begin.size(), b - a - begin.size());
}

std::string Output(std::vector<std::string> argv, int* rc) {
  argv.insert(argv.begin(), "mnemo");
  auto p = test::Start(std::move(argv));
  *rc = p ? p->Wait(60s).value_or(-1) : -1;
  return p ? Joined(p->Lines()) : "";
}

TEST(Docs, TheTopicTableIsWhatTheDeclaredEndpointsSay) {
  const std::string block = Block(Read(test::SourcePath("docs/architecture.md")), "contract");
  ASSERT_FALSE(block.empty()) << "docs/architecture.md has no contract markers";
  int rc = 0;
  const std::string table = Output({"topics", "--contract"}, &rc);
  ASSERT_EQ(rc, 0) << table;
  EXPECT_EQ(block, table) << "docs/architecture.md's topic table differs from `mnemo topics --contract`; paste its output";
  for (const auto& t : dds::topics::kAll) EXPECT_NE(block.find("`" + std::string(t.name) + "`"), std::string::npos) << t.name;
}

// The ROS 2 topic map in docs/operations/ros2.md is what `mnemo ros2 topics` prints.
TEST(Docs, TheRos2TopicMapIsWhatTheDeclaredEndpointsSay) {
  const std::string block = Block(Read(test::SourcePath("docs/operations/ros2.md")), "ros2-topics");
  ASSERT_FALSE(block.empty()) << "docs/operations/ros2.md has no ros2-topics markers";
  int rc = 0;
  const std::string table = Output({"ros2", "topics"}, &rc);
  ASSERT_EQ(rc, 0) << table;
  EXPECT_EQ(block, table) << "docs/operations/ros2.md's topic map differs from `mnemo ros2 topics`; paste its output";
}

// The README's results table is `mnemo bench results` of docs/benchmarks/*.json, the JSON the
// benches printed: no figure in it is typed by hand.
TEST(Docs, TheResultsTableIsWhatTheBenchesWrote) {
  const std::string block = Block(Read(test::SourcePath("README.md")), "results");
  ASSERT_FALSE(block.empty()) << "README.md has no results markers";
  int rc = 0;
  const std::string table = Output({"bench", "results", "--dir", test::SourcePath("docs/benchmarks")}, &rc);
  ASSERT_EQ(rc, 0) << table;
  EXPECT_EQ(block, table) << "README.md's results table differs from `mnemo bench results`; paste its output";
  EXPECT_GT(std::count(table.begin(), table.end(), '\n'), 10) << table;
}

TEST(Docs, TheReadmeIsOneScreen) {
  const std::string readme = Read(test::SourcePath("README.md"));
  ASSERT_FALSE(readme.empty());
  const auto lines = std::count(readme.begin(), readme.end(), '\n');
  EXPECT_LE(lines, 150) << "README.md is " << lines << " lines: the rest belongs in docs/";
  for (const char* must : {"tools/run", "tools/test"}) EXPECT_NE(readme.find(must), std::string::npos) << must;
}

// Backticked tokens that name a file of this tree: they start with one of its top-level folders
// or are one of its root files. Globs, placeholders and build outputs are not files to check.
bool NamesATreePath(const std::string& token) {
  static const std::regex path(R"(^(services|idl|common|deploy|tests|tools|docs)/[A-Za-z0-9_./@+-]*$|^(CMakeLists\.txt|CMakePresets\.json|README\.md|CHANGELOG\.md)$)");
  return std::regex_match(token, path);
}

TEST(Docs, EveryPathAndLinkNamedExists) {
  const std::regex code("`([^`\n]+)`");
  const std::regex link(R"(\]\(([^)\s]+)\))");
  int checked = 0;
  for (const auto& page : Pages()) {
    const std::string text = Read(test::SourcePath(page));
    const std::string dir = page.find('/') == std::string::npos ? "" : page.substr(0, page.rfind('/') + 1);
    for (std::sregex_iterator it(text.begin(), text.end(), code), end; it != end; ++it) {
      std::string token = (*it)[1].str();
      // "file.cc:42", "file.md#anchor", "dir/" all name the file or folder before.
      token = token.substr(0, token.find_first_of(":#"));
      if (!NamesATreePath(token)) continue;
      ++checked;
      EXPECT_TRUE(Exists(test::SourcePath(token))) << page << " names `" << token << "`, which does not exist";
    }
    for (std::sregex_iterator it(text.begin(), text.end(), link), end; it != end; ++it) {
      std::string target = (*it)[1].str();
      if (target.rfind("http", 0) == 0 || target[0] == '#') continue;
      target = target.substr(0, target.find('#'));
      ++checked;
      EXPECT_TRUE(Exists(test::SourcePath(dir + target))) << page << " links to " << target << ", which does not exist";
    }
  }
  EXPECT_GT(checked, 100) << "the docs name paths; the checker found too few";
}

// `mnemo verb [sub] --flag ...` in backticks: the (sub)command exists, and every --flag it shows is
// one its --help lists.
TEST(Docs, EveryMnemoCommandNamedParses) {
  const std::regex command(R"(`(?:[A-Z_]+=\S+ )*mnemo ((?:--security \S+ )?(?:--ros2 )?)([a-z][a-z0-9-]*)( [a-z][a-z-]*)?([^`\n]*)`)");
  std::map<std::string, std::string> help;  // "verb sub" -> --help text
  std::set<std::string> seen;
  for (const auto& page : Pages()) {
    const std::string text = Read(test::SourcePath(page));
    for (std::sregex_iterator it(text.begin(), text.end(), command), end; it != end; ++it) {
      std::string verb = (*it)[2].str(), sub = (*it)[3].str(), rest = (*it)[4].str();
      auto help_of = [&](const std::string& words, int* rc) {
        if (!help.count(words)) {
          std::vector<std::string> argv;
          std::istringstream in(words);
          for (std::string w; in >> w;) argv.push_back(w);
          argv.push_back("--help");
          int r = 0;
          help[words] = Output(argv, &r);
          // CLI11 prints the parent's help for an unknown subcommand: the usage line tells.
          if (r != 0 || help[words].find("mnemo " + words + " [") == std::string::npos) help[words] = "";
        }
        *rc = help[words].empty() ? 1 : 0;
        return help[words];
      };
      int rc = 0;
      std::string words = verb + sub;
      std::string h = help_of(words, &rc);
      if (rc != 0 && !sub.empty()) {  // the second word was an argument, not a subcommand
        rest = sub + rest;
        words = verb;
        h = help_of(words, &rc);
      }
      if (!seen.insert(page + ": mnemo " + words).second && rest.empty()) continue;
      EXPECT_EQ(rc, 0) << page << ": `mnemo " << words << "` is not a command";
      if (rc != 0) continue;
      std::istringstream args(rest);
      for (std::string a; args >> a;) {
        if (a.rfind("--", 0) != 0 || a == "--") continue;
        const std::string flag = a.substr(0, a.find('='));
        EXPECT_NE(h.find(flag), std::string::npos) << page << ": `mnemo " << words << "` has no " << flag;
      }
    }
  }
  EXPECT_GT(seen.size(), 20u) << "the docs name mnemo commands; the checker found too few";
}

}  // namespace
}  // namespace mnemo
