// Runs every file of each fuzz target's regression corpus (tests/fuzz/corpus/<target>/) through
// the target, in the normal build: inputs that once mattered keep being checked. tools/fuzz runs
// the same targets under libFuzzer to find new ones.
#include <dirent.h>

#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "fuzz_entry.h"
#include "test_support.h"

int mnemo_fuzz_ops(const uint8_t* data, size_t size);
int mnemo_fuzz_program(const uint8_t* data, size_t size);
int mnemo_fuzz_tum_lists(const uint8_t* data, size_t size);
int mnemo_fuzz_config(const uint8_t* data, size_t size);
int mnemo_fuzz_state_file(const uint8_t* data, size_t size);

namespace {

// Every corpus file through `target`; the number of files run.
int RunCorpus(const std::string& name, int (*target)(const uint8_t*, size_t)) {
  const std::string dir = mnemo::test::SourcePath("tests/fuzz/corpus/" + name);
  DIR* d = opendir(dir.c_str());
  EXPECT_TRUE(d) << dir;
  if (!d) return 0;
  int n = 0;
  while (dirent* e = readdir(d)) {
    if (e->d_name[0] == '.') continue;
    std::ifstream in(dir + "/" + e->d_name, std::ios::binary);
    std::stringstream buf;
    buf << in.rdbuf();
    const std::string s = buf.str();
    SCOPED_TRACE(e->d_name);
    EXPECT_EQ(target(reinterpret_cast<const uint8_t*>(s.data()), s.size()), 0) << e->d_name;
    ++n;
  }
  closedir(d);
  return n;
}

}  // namespace

TEST(FuzzCorpus, OpsParserSurvivesEveryCorpusInput) { EXPECT_GE(RunCorpus("ops", mnemo_fuzz_ops), 10); }
TEST(FuzzCorpus, ProgramParserSurvivesEveryCorpusInput) { EXPECT_GE(RunCorpus("program", mnemo_fuzz_program), 10); }
TEST(FuzzCorpus, TumListsSurviveEveryCorpusInput) { EXPECT_GE(RunCorpus("tum_lists", mnemo_fuzz_tum_lists), 8); }
TEST(FuzzCorpus, ConfigLoaderSurvivesEveryCorpusInput) { EXPECT_GE(RunCorpus("config", mnemo_fuzz_config), 8); }
TEST(FuzzCorpus, StateFileLoaderSurvivesEveryCorpusInput) {
  EXPECT_GE(RunCorpus("state_file", mnemo_fuzz_state_file), 8);
}
