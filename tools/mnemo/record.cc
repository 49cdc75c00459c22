// `mnemo record`: topics to MCAP, with their timing (`mnemo play` plays them back). Each channel's
// schema is the type's self-contained IDL text (schema encoding `omgidl`) and each message the
// sample's CDR payload as it travelled (message encoding `cdr`, encapsulation header included),
// which is what Foxglove and the MCAP reference readers decode (tests/system checks that with
// @mcap/core and @foxglove/omgidl-serialization).
//
// In ROS 2 mode (--ros2) a recording is a rosbag2 MCAP file, as rosbag2_storage_mcap writes one
// (ros2/rosbag2 jazzy 64717ee8, mcap_storage.cpp): profile "ros2", one `ros2msg` schema per type
// named "pkg/msg/Type" (the .msg text and its dependencies, rosbag2's own layout), channels under
// their ROS 2 names with `offered_qos_profiles` (rosbag2's YAML, Jazzy's strings) and
// `topic_type_hash` (RIHS01) metadata; the messages are the same CDR. Foxglove's ROS 2 decoder
// reads it (tests/system checks that with @foxglove/rosmsg2-serialization).
#include <algorithm>
#include <atomic>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>

#include "commands.h"
#include "core/shutdown.h"
#include "dds_tools.h"
#include "dds/raw_type.h"
#include "dds/topics.h"
#include "idl/builtin.h"
#include "record/mcap.h"
#include "ros2/names.h"

namespace mnemo::tools {
namespace {

struct RecordOptions {
  DdsOptions dds;
  std::string out;
  std::vector<std::string> topics;
  std::vector<std::string> exclude;
  double seconds = 0;
  bool quiet = false;
};

// rosbag2's offered_qos_profiles of a topic's class: one publisher's QoS, as
// rosbag2_storage's qos.cpp writes it (version 9: rmw's strings; "infinite" durations as
// {sec: 9223372036, nsec: 854775807}).
std::string OfferedQosYaml(const dds::TopicSpec& t) {
  std::string history = "keep_last", reliability = "reliable", durability = "volatile";
  int depth = 0;
  switch (t.qos) {
    case dds::QosClass::kFrames: depth = 4; break;
    case dds::QosClass::kLoanedFrames: depth = 4; reliability = "best_effort"; break;
    case dds::QosClass::kCompressed: depth = 2; reliability = "best_effort"; break;
    case dds::QosClass::kState: depth = dds::kRos2StateDepth; durability = "transient_local"; break;
    case dds::QosClass::kEvent: history = "keep_all"; break;
    case dds::QosClass::kJournal: depth = dds::kJournalDepth; durability = "transient_local"; break;
    case dds::QosClass::kSensorData: depth = 5; reliability = "best_effort"; break;
    case dds::QosClass::kRosInput: depth = 5; break;
    case dds::QosClass::kTf: depth = 100; break;
    case dds::QosClass::kTfStatic: depth = 1; durability = "transient_local"; break;
    case dds::QosClass::kRosDefault: depth = 10; break;
    case dds::QosClass::kLatched: depth = 1; durability = "transient_local"; break;
  }
  const std::string infinite = "\n    sec: 9223372036\n    nsec: 854775807";
  return "- history: " + history + "\n  depth: " + std::to_string(depth) + "\n  reliability: " + reliability +
         "\n  durability: " + durability + "\n  deadline:" + infinite + "\n  lifespan:" + infinite +
         "\n  liveliness: automatic\n  liveliness_lease_duration:" + infinite +
         "\n  avoid_ros_namespace_conventions: false";
}

// The topics `o` names (every mnemo topic but the lent frames when none, and in ROS 2 mode the mirrors), less those
// it excludes; false, with the reason on stderr, for an unknown one or a ROS 2 topic without --ros2.
bool TopicsToRecord(const RecordOptions& o, bool ros2, std::vector<const dds::TopicSpec*>* specs) {
  if (o.topics.empty()) {
    // Lent frames are the raw frames again, padded to 640x480 (2.2 MB a sample whatever the
    // image): recorded only when named. The copied topic carries the same frames at their size.
    for (const auto& t : dds::topics::kAll) {
      if (t.qos != dds::QosClass::kLoanedFrames) specs->push_back(&t);
    }
    // A ROS 2 bag has the mirrors too (recording them makes them publish); a ROS 2 camera's own
    // topics only when named.
    if (ros2) {
      for (const auto& t : dds::topics::kRos2) {
        if (t.qos != dds::QosClass::kRosInput) specs->push_back(&t);
      }
    }
  } else {
    for (const auto& name : o.topics) {
      const auto* t = FindTopicOrExplain("record", name);
      if (!t) return false;
      specs->push_back(t);
    }
  }
  for (const auto& name : o.exclude) {
    const auto* t = FindTopicOrExplain("record", name);
    if (!t) return false;
    specs->erase(std::remove(specs->begin(), specs->end(), t), specs->end());
  }
  for (const auto* t : *specs) {
    if (dds::IsRos2Topic(*t) && !ros2) {
      std::cerr << "mnemo record: " << t->name << " is a ROS 2 topic: record it with --ros2\n";
      return false;
    }
  }
  return true;
}

// One schema per type and one channel per topic in `writer`, all declared up front; `channel_ids`
// by topic name. False with `error` when a ROS 2 type has no schema text.
bool DeclareChannels(mcap::Writer& writer, const std::vector<const dds::TopicSpec*>& specs, bool ros2,
                     std::map<std::string, uint16_t, std::less<>>* channel_ids, std::string* error) {
  // One schema per type, one channel per topic, all declared up front.
  std::map<std::string, uint16_t, std::less<>> schema_ids;
  for (const auto* t : specs) {
    if (ros2) {
      // ROS 2's names for everything, raw frames too (a bag of them plays as a ROS 2 topic).
      const std::string type = ros2::InterfaceName(t->type);
      auto& sid = schema_ids[type];
      if (!sid) {
        std::string text;
        if (!ros2::BuiltinStore().SchemaText(type, &text, error)) {
          return false;
        }
        sid = writer.AddSchema(type, "ros2msg", text);
      }
      const std::string dds_name = dds::IsRos2Topic(*t) ? std::string(t->name) : ros2::DdsTopicName(t->name);
      (*channel_ids)[std::string(t->name)] = writer.AddChannel(
          sid, ros2::RosTopicName(dds_name), "cdr",
          {{"offered_qos_profiles", OfferedQosYaml(*t)}, {"topic_type_hash", ros2::TypeHashOf(t->type)}});
      continue;
    }
    auto& sid = schema_ids[std::string(t->type)];
    if (!sid) sid = writer.AddSchema(std::string(t->type), "omgidl", idl::BuiltinSchemaText(t->type));
    (*channel_ids)[std::string(t->name)] =
        writer.AddChannel(sid, std::string(t->name), "cdr", {{"qos", std::string(dds::QosClassName(t->qos))}});
  }
  return true;
}

int Record(const RecordOptions& o) {
  const bool ros2 = dds::Ros2FromEnvironment();
  std::vector<const dds::TopicSpec*> specs;
  if (!TopicsToRecord(o, ros2, &specs)) return 2;
  std::string error;
  mcap::WriterOptions wo;
  if (ros2) wo.profile = "ros2";
  auto writer = mcap::Writer::Create(o.out, wo, &error);
  if (!writer) {
    std::cerr << "mnemo record: " << error << "\n";
    return 1;
  }
  std::map<std::string, uint16_t, std::less<>> channel_ids;
  if (!DeclareChannels(*writer, specs, ros2, &channel_ids, &error)) {
    std::cerr << "mnemo record: " << error << "\n";
    return 1;
  }
  auto participant = OpenToolParticipant(o.dds, "mnemo/cli record", nullptr, &error);
  if (!participant) {
    std::cerr << "mnemo record: " << error << "\n";
    return 1;
  }
  // Reader callbacks come from several Fast DDS threads; the file takes one message at a time.
  std::mutex m;
  std::map<uint16_t, uint32_t> sequence;
  std::atomic<bool> failed{false};
  std::vector<std::unique_ptr<dds::RawReader>> readers;
  for (const auto* t : specs) {
    const uint16_t channel = channel_ids.find(t->name)->second;
    auto r = dds::RawReader::Create(
        *participant, *t,
        [&, channel](const dds::RawSample& s, const dds::RawMeta& meta) {
          if (!meta.valid_data) return;
          const uint64_t now = static_cast<uint64_t>(NowNs());
          std::lock_guard<std::mutex> lock(m);
          if (failed) return;
          std::string why;
          const uint64_t publish = meta.source_ns > 0 ? static_cast<uint64_t>(meta.source_ns) : now;
          if (!writer->Write(channel, sequence[channel]++, now, publish, s.bytes.data(), s.bytes.size(), &why)) {
            std::cerr << "mnemo record: " << why << "\n";
            failed = true;
            RequestShutdown();
          }
        },
        &error, /*observer=*/true);
    if (!r) {
      std::cerr << "mnemo record: " << error << "\n";
      return 1;
    }
    readers.push_back(std::move(r));
  }
  if (!o.quiet) std::cerr << "mnemo record: recording " << specs.size() << " topic(s) to " << o.out << "\n";
  // Until the end, say when a topic's writers come and go: a user sees what is being recorded,
  // and a script can wait for "writer(s) on T" before it publishes (best-effort samples written
  // before the reader matched are lost).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int64_t>(o.seconds * 1000));
  std::vector<size_t> matched(readers.size(), 0);
  while (!WaitForShutdown(std::chrono::milliseconds(100))) {
    for (size_t i = 0; i < readers.size(); ++i) {
      const size_t n = readers[i]->matched();
      if (n != matched[i] && !o.quiet) {
        std::cerr << "mnemo record: " << n << " writer(s) on " << specs[i]->name << "\n";
      }
      matched[i] = n;
    }
    if (o.seconds > 0 && std::chrono::steady_clock::now() >= deadline) break;
  }
  readers.clear();  // no callback runs after this
  participant.reset();
  if (!writer->Close(&error)) {
    std::cerr << "mnemo record: " << error << "\n";
    return 1;
  }
  if (!o.quiet) {
    std::cerr << "mnemo record: " << writer->message_count() << " messages, " << writer->bytes_written()
              << " bytes in " << o.out << "\n";
  }
  return failed ? 1 : 0;
}

}  // namespace

void AddRecordCommand(CLI::App& app, int* exit_code) {
  auto r = std::make_shared<RecordOptions>();
  auto* record = app.add_subcommand(
      "record", "record topics to an MCAP file (Foxglove and MCAP tools open it; with --ros2 a rosbag2 MCAP file)");
  record->add_option("-o,--out", r->out, "the .mcap file to write")->required();
  record->add_option("--topic", r->topics,
                     "a topic to record (repeat; default: every mnemo topic but mnemo/camera/frames_lent, with --ros2 also the ROS 2 mirror topics)");
  record->add_option("--exclude", r->exclude, "a topic not to record (repeat), e.g. mnemo/camera/frames");
  record->add_option("--seconds", r->seconds, "stop after this long (0: at Ctrl-C)");
  record->add_flag("--quiet", r->quiet, "no progress on stderr");
  AddDdsOptions(*record, &r->dds);
  record->callback([r, exit_code] { *exit_code = Record(*r); });
}

}  // namespace mnemo::tools
