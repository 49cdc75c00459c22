// The trainer's state database: what a restarted trainer resumes from.
#include <sqlite3.h>

#include <filesystem>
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

// A file another process holds locked (past the 5 s busy timeout) is not a damaged one: the
// open fails and says so, and the file stays where it is (moving it would take another owner's
// live database, -wal and all, away from it).
TEST(TrainerStore, AFileLockedByAnotherOwnerIsRefusedNotMovedAside) {
  const std::string dir = test::TempDir("trainer_store_locked");
  const std::string path = dir + "/trainer.db";
  std::string error, aside;
  ASSERT_TRUE(TrainerStore::Open(path, &error, &aside)) << error;  // a good file, closed again
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &other), SQLITE_OK);
  // Exclusive locking mode plus a write: in WAL mode this is what keeps even readers out.
  ASSERT_EQ(sqlite3_exec(other, "PRAGMA locking_mode=EXCLUSIVE; BEGIN IMMEDIATE; "
                                "INSERT INTO meta (key, value) VALUES ('held', 'by the test'); COMMIT;",
                         nullptr, nullptr, nullptr),
            SQLITE_OK)
      << sqlite3_errmsg(other);
  EXPECT_FALSE(TrainerStore::Open(path, &error, &aside));
  EXPECT_NE(error.find("cannot check"), std::string::npos) << error;
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_TRUE(aside.empty()) << aside;
  sqlite3_close(other);
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".quarantined."), std::string::npos) << e.path();
  }
  EXPECT_TRUE(TrainerStore::Open(path, &error, &aside)) << error;  // released: opens as before
}

}  // namespace
}  // namespace mnemo::trainer
