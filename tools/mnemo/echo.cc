// `mnemo echo`: a topic's samples as JSON lines. Debian 12 ships no generic DDS command line (no
// ros2, no python cyclonedds; `fastdds` has only `discovery` and `shm`), and since mnemo sends no
// XTypes type objects on the wire (they break Cyclone DDS 0.10 and crash Fast DDS 2.9 peers, see
// participant.cc), samples decode with the IDL compiled in (common/idl), the same text the
// mnemo/types topic and recordings carry.
#include <iostream>
#include <mutex>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "core/shutdown.h"
#include "dds/raw_type.h"
#include "dds/topics.h"
#include "dds_tools.h"
#include "idl/builtin.h"
#include "idl/cdr_json.h"
#include "ros2/names.h"

namespace mnemo::tools {
namespace {

struct EchoOptions {
  DdsOptions dds;
  std::string topic;
  int count = 0;
  double seconds = 0;
  size_t max_inline_bytes = 64;
  bool enum_numbers = false;
  bool meta = false;
};

int Echo(const EchoOptions& o) {
  const auto* spec = FindTopicOrExplain("echo", o.topic);
  if (!spec) return 2;
  // mnemo's types by mnemo's IDL (the same CDR in ROS 2 mode), ROS 2's by their .msg definitions.
  const idl::Schema* ros2_schema = dds::IsRos2Topic(*spec) ? ros2::Ros2Schema(spec->type) : nullptr;
  const idl::Schema& schema = ros2_schema ? *ros2_schema : idl::BuiltinSchema();
  idl::DecodeOptions decode;
  decode.max_inline_bytes = o.max_inline_bytes;
  decode.enum_names = !o.enum_numbers;
  std::string error;
  auto participant = OpenToolParticipant(o.dds, "mnemo/cli echo", nullptr, &error);
  if (!participant) {
    std::cerr << "mnemo echo: " << error << "\n";
    return 1;
  }
  std::mutex m;
  int printed = 0;
  int64_t undecodable = 0;
  auto reader = dds::RawReader::Create(
      *participant, *spec,
      [&](const dds::RawSample& s, const dds::RawMeta& meta) {
        if (!meta.valid_data) return;
        nlohmann::json data;
        std::string why;
        std::lock_guard<std::mutex> lock(m);
        if (o.count > 0 && printed >= o.count) return;
        if (!idl::DecodeCdr(schema, spec->type, s.bytes.data(), s.bytes.size(), decode, &data, &why)) {
          ++undecodable;
          std::cerr << "mnemo echo: a sample on " << spec->name << " does not decode as " << spec->type << ": " << why
                    << "\n";
          return;
        }
        if (o.meta) {
          data = {{"topic", spec->name}, {"writer", meta.writer}, {"source_time", meta.source_ns * 1e-9},
                  {"receive_time", NowNs() * 1e-9}, {"data", std::move(data)}};
        }
        std::cout << data.dump() << std::endl;
        if (o.count > 0 && ++printed >= o.count) RequestShutdown();
      },
      &error, /*observer=*/true);
  if (!reader) {
    std::cerr << "mnemo echo: " << error << "\n";
    return 1;
  }
  if (o.seconds > 0) {
    WaitForShutdown(std::chrono::milliseconds(static_cast<int64_t>(o.seconds * 1000)));
  } else {
    WaitForShutdown();
  }
  reader.reset();
  if (undecodable > 0) return 1;
  return (o.count > 0 && printed < o.count) ? 1 : 0;
}

}  // namespace

void AddEchoCommand(CLI::App& app, int* exit_code) {
  auto e = std::make_shared<EchoOptions>();
  auto* echo = app.add_subcommand("echo", "print a topic's samples as JSON lines (decoded by mnemo's IDL)");
  echo->add_option("topic", e->topic, "topic name, e.g. mnemo/health")->required();
  AddDdsOptions(*echo, &e->dds);
  echo->add_option("--count", e->count, "stop after this many samples (exit 1 if fewer came)");
  echo->add_option("--seconds", e->seconds, "stop after this long (0: at Ctrl-C)");
  echo->add_option("--bytes", e->max_inline_bytes, "octet sequences up to this long print as base64, longer as their size")
      ->capture_default_str();
  echo->add_flag("--enum-numbers", e->enum_numbers, "enums as numbers, not names");
  echo->add_flag("--meta", e->meta, "wrap each sample with its topic, writer and source/receive times");
  echo->callback([e, exit_code] { *exit_code = Echo(*e); });
}

}  // namespace mnemo::tools
