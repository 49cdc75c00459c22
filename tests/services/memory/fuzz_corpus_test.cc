// Runs every file of the ops fuzzer's regression corpus through the same entry point the fuzzer
// uses, under the normal build: inputs that once mattered keep being checked.
#include <dirent.h>

#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "test_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

TEST(FuzzCorpus, OpsParserSurvivesEveryCorpusInput) {
  const std::string dir = mnemo::test::SourcePath("tests/services/memory/fuzz_corpus");
  DIR* d = opendir(dir.c_str());
  ASSERT_TRUE(d) << dir;
  int n = 0;
  while (dirent* e = readdir(d)) {
    if (e->d_name[0] == '.') continue;
    std::ifstream in(dir + "/" + e->d_name, std::ios::binary);
    std::stringstream buf;
    buf << in.rdbuf();
    const std::string s = buf.str();
    EXPECT_EQ(LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(s.data()), s.size()), 0) << e->d_name;
    ++n;
  }
  closedir(d);
  EXPECT_GE(n, 10);
}
