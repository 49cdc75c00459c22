#include "core/config.h"

#include <fstream>

#include <gtest/gtest.h>

#include "service/service_runtime.h"
#include "test_config.pb.h"
#include "test_support.h"

namespace mnemo {
namespace {

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = test::TempDir("config") + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(ConfigLoader, ReadsFileThenOverridesAndKeepsDefaults) {
  const auto path = WriteFile("ok.pbtxt", "service { dds { domain_id: 7 } }\nrate_hz: 30\n");
  test::TestServiceConfig cfg;
  ConfigLoader loader;
  ConfigError err;
  ASSERT_TRUE(loader.Load(path, {"name=kitchen bot", "mode=REPLAY", "inner.size=9", "tags=a", "tags=b"}, &cfg, &err))
      << err.ToString();
  EXPECT_EQ(cfg.service().dds().domain_id(), 7);
  EXPECT_DOUBLE_EQ(cfg.rate_hz(), 30.0);
  EXPECT_EQ(cfg.name(), "kitchen bot");
  EXPECT_EQ(cfg.mode(), test::TestServiceConfig::REPLAY);
  EXPECT_EQ(cfg.inner().size(), 9);
  ASSERT_EQ(cfg.tags_size(), 2);
  EXPECT_EQ(cfg.service().health_period_s(), 1.0);  // default untouched
}

TEST(ConfigLoader, UnknownFieldNamesFileLineAndField) {
  const auto path = WriteFile("unknown.pbtxt", "rate_hz: 5\n\nservice {\n  dds { domian_id: 3 }\n}\n");
  test::TestServiceConfig cfg;
  ConfigLoader loader;
  ConfigError err;
  ASSERT_FALSE(loader.Load(path, {}, &cfg, &err));
  EXPECT_EQ(err.file, path);
  EXPECT_EQ(err.line, 4);
  EXPECT_EQ(err.field, "domian_id");
  EXPECT_NE(err.ToString().find(path + ":4:"), std::string::npos) << err.ToString();
}

TEST(ConfigLoader, BadValueTypeIsRejectedWithLine) {
  const auto path = WriteFile("badvalue.pbtxt", "rate_hz: fast\n");
  test::TestServiceConfig cfg;
  ConfigLoader loader;
  ConfigError err;
  ASSERT_FALSE(loader.Load(path, {}, &cfg, &err));
  EXPECT_EQ(err.line, 1);
}

TEST(ConfigLoader, MissingFileIsNamed) {
  test::TestServiceConfig cfg;
  ConfigLoader loader;
  ConfigError err;
  ASSERT_FALSE(loader.Load("/nonexistent/cfg.pbtxt", {}, &cfg, &err));
  EXPECT_NE(err.ToString().find("/nonexistent/cfg.pbtxt"), std::string::npos);
}

TEST(ConfigLoader, OverrideErrorsNameTheField) {
  test::TestServiceConfig cfg;
  ConfigLoader loader;
  ConfigError err;
  EXPECT_FALSE(loader.Load("", {"nosuch=1"}, &cfg, &err));
  EXPECT_EQ(err.file, "--set");
  EXPECT_NE(err.message.find("nosuch"), std::string::npos);
  EXPECT_FALSE(loader.Load("", {"rate_hz.x=1"}, &cfg, &err));
  EXPECT_FALSE(loader.Load("", {"rate_hz=abc"}, &cfg, &err));
  EXPECT_EQ(err.field, "rate_hz");
  EXPECT_FALSE(loader.Load("", {"mode=WALK"}, &cfg, &err));
  EXPECT_FALSE(loader.Load("", {"no-equals-sign"}, &cfg, &err));
}

TEST(ConfigLoader, ValidationErrorPointsAtTheLineThatSetIt) {
  const auto path = WriteFile("invalid.pbtxt", "rate_hz: 1\nservice {\n  dds {\n    domain_id: 500\n  }\n}\n");
  test::TestServiceConfig cfg;
  ConfigLoader loader;
  ConfigError err;
  ServiceArgs args;
  args.config_path = path;
  ASSERT_FALSE(LoadServiceConfig(args, &cfg, &loader, &err));
  EXPECT_EQ(err.line, 4);
  EXPECT_EQ(err.field, "service.dds.domain_id");
  EXPECT_NE(err.message.find("500"), std::string::npos);
}

TEST(ConfigLoader, CommandLineShortcutsOverrideTheFile) {
  const auto path = WriteFile("shortcut.pbtxt", "service { dds { domain_id: 4 } log { level: \"debug\" } }\n");
  test::TestServiceConfig cfg;
  ConfigLoader loader;
  ConfigError err;
  ServiceArgs args;
  args.config_path = path;
  args.domain_id = 12;
  args.log_level = "warn";
  ASSERT_TRUE(LoadServiceConfig(args, &cfg, &loader, &err)) << err.ToString();
  EXPECT_EQ(cfg.service().dds().domain_id(), 12);
  EXPECT_EQ(cfg.service().log().level(), "warn");

  args.log_level = "loud";
  EXPECT_FALSE(LoadServiceConfig(args, &cfg, &loader, &err));
  EXPECT_EQ(err.field, "service.log.level");
  EXPECT_EQ(err.file, "--set");
}

}  // namespace
}  // namespace mnemo
