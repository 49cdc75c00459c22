// The trainer's state database: what a restarted trainer resumes from.
#include <fstream>

#include <gtest/gtest.h>

#include "test_support.h"
#include "trainer_store.h"

namespace mnemo::trainer {
namespace {

records::EpisodeRecord Record(const std::string& id) {
  records::EpisodeRecord r;
  r.set_episode_id(id);
  r.set_robot_id("robot_0");
  r.set_complete(true);
  return r;
}

TEST(TrainerStore, KeepsTheLastStateAndTheLearnedRecordsInOrderAcrossAReopen) {
  const std::string path = test::TempDir("trainer_store") + "/trainer.db";
  std::string error, aside;
  {
    auto s = TrainerStore::Open(path, &error, &aside);
    ASSERT_TRUE(s) << error;
    EXPECT_TRUE(aside.empty());
    records::TrainerState st;
    bool found = true;
    ASSERT_TRUE(s->Load(&st, &found, &error)) << error;
    EXPECT_FALSE(found) << "a new file holds no state";
    st.set_run_id("run");
    st.set_policy_version(1);
    const auto b = Record("run/b"), a = Record("run/a");
    ASSERT_TRUE(s->Save(st, &b, &error)) << error;
    st.set_policy_version(2);
    ASSERT_TRUE(s->Save(st, &a, &error)) << error;
    ASSERT_TRUE(s->Save(st, &a, &error)) << error;  // a record is kept once
    st.mutable_assigner()->set_serial(7);
    ASSERT_TRUE(s->Save(st, nullptr, &error)) << error;
  }
  auto s = TrainerStore::Open(path, &error, &aside);
  ASSERT_TRUE(s) << error;
  records::TrainerState st;
  bool found = false;
  ASSERT_TRUE(s->Load(&st, &found, &error)) << error;
  ASSERT_TRUE(found);
  EXPECT_EQ(st.run_id(), "run");
  EXPECT_EQ(st.policy_version(), 2u);
  EXPECT_EQ(st.assigner().serial(), 7u);
  std::vector<std::string> order;
  ASSERT_TRUE(s->ForEachLearned([&](const records::EpisodeRecord& r) {
    order.push_back(r.episode_id());
    return true;
  }, &error)) << error;
  EXPECT_EQ(order, (std::vector<std::string>{"run/b", "run/a"})) << "in the order learned, not by id";
}

TEST(TrainerStore, ADamagedFileIsMovedAsideAndANewOneMade) {
  const std::string dir = test::TempDir("trainer_store_bad");
  const std::string path = dir + "/trainer.db";
  {
    std::ofstream f(path, std::ios::binary);
    f << std::string(8192, 'x');  // not a database
  }
  std::string error, aside;
  auto s = TrainerStore::Open(path, &error, &aside);
  ASSERT_TRUE(s) << error;
  EXPECT_NE(aside.find(path + ".quarantined."), std::string::npos) << aside;
  records::TrainerState st;
  bool found = true;
  ASSERT_TRUE(s->Load(&st, &found, &error)) << error;
  EXPECT_FALSE(found);
  EXPECT_FALSE(TrainerStore::Open(dir + "/no/such/dir/trainer.db", &error, &aside));
  EXPECT_NE(error.find("no/such/dir/trainer.db"), std::string::npos) << error;
}

}  // namespace
}  // namespace mnemo::trainer
