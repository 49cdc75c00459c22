// ROS 2 message definitions, type hashes and schemas (common/ros2/interfaces.h, mnemo_msgs.h,
// names.h): against the hashes ROS 2 builds publish, and against two independent implementations
// in Python (tests/ros2/rihs01.py, tests/ros2/ros2msg_schema.py; see tests/ros2/SOURCE.md).
#include <dirent.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "idl/builtin.h"
#include "idl/cdr_json.h"
#include "ros2/interfaces.h"
#include "ros2/mnemo_msgs.h"
#include "ros2/names.h"
#include "test_support.h"

namespace mnemo::ros2 {
namespace {

using namespace std::chrono_literals;

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The standard messages plus test_msgs (bounded strings and sequences, arrays, constants, defaults,
// an empty message: the cases the standard types lack).
MsgStore StoreWithTestMsgs() {
  MsgStore store = BuiltinStore();
  const std::string dir = test::SourcePath("tests/ros2/msg/test_msgs/msg");
  DIR* d = opendir(dir.c_str());
  EXPECT_NE(d, nullptr) << dir;
  if (!d) return store;
  while (dirent* e = readdir(d)) {
    const std::string f = e->d_name;
    if (f.size() < 5 || f.substr(f.size() - 4) != ".msg") continue;
    std::string error;
    EXPECT_TRUE(store.Add("test_msgs/msg/" + f.substr(0, f.size() - 4), ReadFile(dir + "/" + f), &error)) << error;
  }
  closedir(d);
  return store;
}

// Runs `argv` (python3 and a script) and returns its output lines; fails the test if it fails.
std::vector<std::string> RunScript(std::vector<std::string> argv) {
  Subprocess::Options o;
  o.argv = std::move(argv);
  std::string error;
  auto p = Subprocess::Start(o, &error);
  EXPECT_TRUE(p) << error;
  if (!p) return {};
  EXPECT_EQ(p->Wait(60s).value_or(-1), 0);
  return p->Lines();
}

TEST(Ros2Interfaces, HashesEqualThoseRos2BuildsPublish) {
  const MsgStore store = StoreWithTestMsgs();
  std::ifstream f(test::SourcePath("tests/ros2/rihs01_vectors.tsv"));
  std::string line;
  int checked = 0;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream cols(line);
    std::string type, expected;
    std::getline(cols, type, '\t');
    std::getline(cols, expected, '\t');
    std::string hash, error;
    ASSERT_TRUE(store.TypeHash(type, &hash, &error)) << type << ": " << error;
    EXPECT_EQ(hash, expected) << type;
    ++checked;
  }
  // The 33 standard types mnemo uses and 13 of test_msgs.
  EXPECT_EQ(checked, 46);
}

TEST(Ros2Interfaces, HashedTextIsRosidlsJson) {
  std::string json, error;
  ASSERT_TRUE(BuiltinStore().HashedJson("std_msgs/msg/Header", &json, &error)) << error;
  EXPECT_EQ(json,
            "{\"type_description\": {\"type_name\": \"std_msgs/msg/Header\", \"fields\": [{\"name\": \"stamp\", \"type\": "
            "{\"type_id\": 1, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"builtin_interfaces/msg/Time\"}}, "
            "{\"name\": \"frame_id\", \"type\": {\"type_id\": 17, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": "
            "\"\"}}]}, \"referenced_type_descriptions\": [{\"type_name\": \"builtin_interfaces/msg/Time\", \"fields\": [{\"name\": "
            "\"sec\", \"type\": {\"type_id\": 6, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"\"}}, {\"name\": "
            "\"nanosec\", \"type\": {\"type_id\": 7, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"\"}}]}]}");
  EXPECT_EQ(TypeHashUserData(TypeHashOf("std_msgs::msg::dds_::Header_")),
            "typehash=RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01;");
}

TEST(Ros2Interfaces, BadDefinitionsAreRefusedWithTheLine) {
  MsgDefinition d;
  std::string error;
  EXPECT_FALSE(ParseMsg("p/msg/A", "uint8 ok\nfloat64\n", &d, &error));
  EXPECT_NE(error.find("line 2"), std::string::npos) << error;
  EXPECT_FALSE(ParseMsg("p/msg/A", "uint8[<=x] bad\n", &d, &error));
  EXPECT_NE(error.find("bound"), std::string::npos) << error;
  MsgStore store;
  ASSERT_TRUE(store.Add("p/msg/A", "B b\n", &error)) << error;
  std::string hash;
  EXPECT_FALSE(store.TypeHash("p/msg/A", &hash, &error));
  EXPECT_NE(error.find("p/msg/B"), std::string::npos) << error;
}

TEST(Ros2Interfaces, MnemoMsgsKeepTheIdlsLayout) {
  const MnemoMsgsPackage& p = BuiltinMnemoMsgs();
  // Every struct of mnemo's IDL has its message.
  for (const auto& [name, def] : idl::BuiltinSchema().structs()) {
    EXPECT_TRUE(p.msgs.count(name.substr(std::string("mnemo::msg::").size()))) << name;
  }
  EXPECT_EQ(p.msgs.at("Health"),
            "# mnemo::msg::Health, generated from mnemo's IDL (idl/mnemo/msg) by `mnemo ros2 msgs`: edit the IDL, not this "
            "file.\n\n"
            "# mnemo::msg::ServiceState (an IDL enum: uint32 on the wire)\n"
            "uint32 SERVICE_STARTING=0\nuint32 SERVICE_RUNNING=1\nuint32 SERVICE_DEGRADED=2\nuint32 SERVICE_STOPPING=3\n\n"
            "string service  # a DDS key in mnemo's own naming\n"
            "string instance  # a DDS key in mnemo's own naming\n"
            "uint32 state\nstring version\nTime stamp\nfloat64 uptime_s\nCounter[] counters\nstring last_error\n"
            "string robot_id\n");
  const std::string& frame = p.msgs.at("Frame");
  for (const char* line : {"\nstring<=64 robot_id\n", "\nuint64 seq\n", "\nPose world_t_camera  # world_T_camera in the IDL\n",
                           "\nuint8[<=921600] color\n", "\nDetection[<=128] detections\n"}) {
    EXPECT_NE(frame.find(line), std::string::npos) << line << " in\n" << frame;
  }
  EXPECT_NE(p.msgs.at("Room").find("\nuint32 type\n"), std::string::npos);
  EXPECT_NE(p.package_xml.find("<name>mnemo_msgs</name>"), std::string::npos);
  EXPECT_NE(p.package_xml.find("<member_of_group>rosidl_interface_packages</member_of_group>"), std::string::npos);
  EXPECT_NE(p.cmake_lists.find("  \"msg/Health.msg\"\n"), std::string::npos);
  EXPECT_NE(p.dds_idl.at("Health").find("struct Health_ {\n  string service;\n"), std::string::npos);
  EXPECT_NE(p.dds_idl.at("Frame").find("  sequence<uint8, 921600> color;\n"), std::string::npos);
}

TEST(Ros2Interfaces, NamesOnTheRos2Graph) {
  EXPECT_EQ(DdsTopicName("mnemo/health"), "rt/mnemo/health");
  EXPECT_EQ(DdsTypeName("mnemo::msg::Health"), "mnemo_msgs::msg::dds_::Health_");
  EXPECT_EQ(InterfaceName("mnemo::msg::Health"), "mnemo_msgs/msg/Health");
  EXPECT_EQ(InterfaceName("mnemo_msgs::msg::dds_::Health_"), "mnemo_msgs/msg/Health");
  EXPECT_EQ(InterfaceName("sensor_msgs::msg::dds_::Image_"), "sensor_msgs/msg/Image");
  EXPECT_EQ(InterfaceName("sensor_msgs::msg::Image"), "");
  EXPECT_EQ(RosTopicName("rt/tf"), "/tf");
  EXPECT_EQ(RosTopicName("mnemo/camera/frames"), "/mnemo/camera/frames");
  EXPECT_EQ(TypeHashOf("no::such::Type"), "");
  EXPECT_EQ(TypeHashOf("mnemo::msg::Health"), TypeHashOf("mnemo_msgs::msg::dds_::Health_"));
}

// `mnemo echo /tf`: ROS 2's types decode by their .msg definitions (arrays, nested messages).
TEST(Ros2Interfaces, StandardTypesDecodeByTheirDefinitions) {
  const idl::Schema* schema = Ros2Schema("sensor_msgs::msg::dds_::CameraInfo_");
  ASSERT_NE(schema, nullptr);
  // A CameraInfo: header (stamp 7 s 8 ns, frame "c"), 2x1, "plumb_bob", d = [], k..p, binning, roi.
  std::vector<uint8_t> b = {0, 1, 0, 0};
  auto put = [&](const void* p, size_t n, size_t align) {
    while ((b.size() - 4) % align) b.push_back(0);
    const auto* c = static_cast<const uint8_t*>(p);
    b.insert(b.end(), c, c + n);
  };
  auto u32 = [&](uint32_t v) { put(&v, 4, 4); };
  auto str = [&](const std::string& s) {
    u32(static_cast<uint32_t>(s.size() + 1));
    put(s.c_str(), s.size() + 1, 1);
  };
  u32(7);
  u32(8);
  str("c");
  u32(1);
  u32(2);
  str("plumb_bob");
  u32(0);
  for (int i = 0; i < 9 + 9 + 12; ++i) {
    const double v = i;
    put(&v, 8, 8);
  }
  for (int i = 0; i < 2; ++i) u32(0);
  for (int i = 0; i < 4; ++i) u32(0);
  const uint8_t f = 1;
  put(&f, 1, 1);
  nlohmann::json out;
  std::string error;
  ASSERT_TRUE(idl::DecodeCdr(*schema, "sensor_msgs::msg::dds_::CameraInfo_", b.data(), b.size(), {}, &out, &error)) << error;
  EXPECT_EQ(out["header"]["frame_id"], "c");
  EXPECT_EQ(out["distortion_model"], "plumb_bob");
  EXPECT_EQ(out["k"].size(), 9u);
  EXPECT_EQ(out["p"][11], 29.0);
  EXPECT_EQ(out["roi"]["do_rectify"], true);
  EXPECT_EQ(Ros2Schema("mnemo::msg::Health"), nullptr);  // mnemo's own decode by mnemo's IDL
}

// The Python implementations (which matched 355 published hashes and rosbag2's own bags) give
// the same hash and the same schema text for every type mnemo speaks: ROS 2's and mnemo_msgs.
TEST(Ros2Interfaces, HashesAndSchemasAgreeWithTheReferenceScripts) {
  const std::string dir = test::TempDir("ros2_interfaces");
  std::string error;
  ASSERT_TRUE(WriteMnemoMsgs(BuiltinMnemoMsgs(), dir, false, &error)) << error;
  std::vector<std::string> argv = {"/usr/bin/env", "python3", test::SourcePath("tests/ros2/rihs01.py"), "-I",
                                   test::SourcePath("idl/ros2/msg"), "-I", dir};
  std::vector<std::string> types;
  for (const auto& [name, d] : BuiltinStore().types()) types.push_back(name);
  argv.insert(argv.end(), types.begin(), types.end());
  const auto lines = RunScript(argv);
  ASSERT_EQ(lines.size(), types.size());
  for (size_t i = 0; i < types.size(); ++i) {
    std::string hash;
    ASSERT_TRUE(BuiltinStore().TypeHash(types[i], &hash, &error)) << error;
    EXPECT_EQ(lines[i], types[i] + "\t" + hash);
  }
  for (const std::string type : {"mnemo_msgs/msg/Frame", "mnemo_msgs/msg/EpisodeRecord", "mnemo_msgs/msg/MemoryState",
                                 "visualization_msgs/msg/MarkerArray", "tf2_msgs/msg/TFMessage", "vision_msgs/msg/Detection2DArray",
                                 "sensor_msgs/msg/CameraInfo", "diagnostic_msgs/msg/DiagnosticArray"}) {
    const bool mnemo = type.rfind("mnemo_msgs/", 0) == 0;
    const auto out = RunScript({"/usr/bin/env", "python3", test::SourcePath("tests/ros2/ros2msg_schema.py"),
                          mnemo ? dir : test::SourcePath("idl/ros2/msg"), type});
    std::string expected;
    for (size_t i = 0; i < out.size(); ++i) expected += (i ? "\n" : "") + out[i];
    std::string text;
    ASSERT_TRUE(BuiltinStore().SchemaText(type, &text, &error)) << error;
    while (!text.empty() && text.back() == '\n') text.pop_back();  // line by line: the last newline is not seen
    EXPECT_EQ(text, expected) << type;
  }
}

}  // namespace
}  // namespace mnemo::ros2
