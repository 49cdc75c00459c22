// `mnemo play`: a recording's messages (mnemo record's MCAP, or a rosbag2 MCAP file of mnemo's
// ROS 2 topics) published again with their recorded timing.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <map>
#include <thread>

#include "commands.h"
#include "core/shutdown.h"
#include "dds/raw_type.h"
#include "dds/topics.h"
#include "dds_tools.h"
#include "record/mcap.h"
#include "ros2/names.h"

namespace mnemo::tools {
namespace {

struct PlayOptions {
  DdsOptions dds;
  std::string in;
  double rate = 1.0;
  double wait_readers_s = 0;
  std::vector<std::string> topics;
};

struct Pending {
  uint16_t channel;
  uint64_t log_time;
  std::vector<uint8_t> data;
};

int Play(const PlayOptions& o) {
  if (o.rate <= 0) {
    std::cerr << "mnemo play: --rate must be positive\n";
    return 2;
  }
  for (const auto& name : o.topics) {
    if (!FindTopicOrExplain("play", name)) return 2;
  }
  // Read it all first: a bad file is refused before anything is published.
  std::map<uint16_t, mcap::Channel> channels;
  std::map<uint16_t, std::string> schema_names;
  std::vector<Pending> messages;
  mcap::ReadCallbacks cb;
  cb.on_schema = [&](const mcap::Schema& s) { schema_names[s.id] = s.name; };
  cb.on_channel = [&](const mcap::Channel& c) { channels[c.id] = c; };
  cb.on_message = [&](const mcap::Message& msg) {
    messages.push_back({msg.channel_id, msg.log_time, std::vector<uint8_t>(msg.data, msg.data + msg.size)});
    return true;
  };
  mcap::ReadSummary summary;
  std::string error;
  if (!mcap::ReadFile(o.in, cb, /*allow_truncated=*/true, &summary, &error)) {
    std::cerr << "mnemo play: " << error << "\n";
    return 1;
  }
  if (!summary.complete) std::cerr << "mnemo play: " << o.in << " is truncated; playing its complete part\n";
  auto participant = OpenToolParticipant(o.dds, "mnemo/cli play", nullptr, &error);
  if (!participant) {
    std::cerr << "mnemo play: " << error << "\n";
    return 1;
  }
  std::map<uint16_t, std::unique_ptr<dds::RawWriter>> writers;
  for (const auto& [id, c] : channels) {
    const auto* spec = dds::topics::Find(c.topic);
    if (!o.topics.empty() && std::find(o.topics.begin(), o.topics.end(), c.topic) == o.topics.end()) continue;
    // The player's participant announces mnemo/types itself (typed, with this build's IDL); a raw
    // writer beside it cannot share the topic, and the recorded announcements say nothing new.
    if (spec && spec->name == dds::topics::kTypes.name) continue;
    // A rosbag2 file names the type as ROS 2 does (mnemo_msgs/msg/Health), mnemo's as registered.
    const bool same_type = spec && (schema_names[c.schema_id] == spec->type ||
                                    schema_names[c.schema_id] == ros2::InterfaceName(spec->type));
    if (!spec || c.message_encoding != "cdr" || !same_type) {
      std::cerr << "mnemo play: skipping channel " << c.topic << ": not a mnemo topic of this version\n";
      continue;
    }
    auto w = dds::RawWriter::Create(*participant, *spec, &error);
    if (!w) {
      std::cerr << "mnemo play: " << error << "\n";
      return 1;
    }
    writers[id] = std::move(w);
  }
  if (o.wait_readers_s > 0) {
    // One deadline for all: topics nobody reads must not add their waits up.
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int64_t>(o.wait_readers_s * 1000));
    for (auto& [id, w] : writers) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() > 0) w->WaitForMatched(1, left);
    }
  }
  std::stable_sort(messages.begin(), messages.end(),
                   [](const Pending& a, const Pending& b) { return a.log_time < b.log_time; });
  const auto start = std::chrono::steady_clock::now();
  const uint64_t t0 = messages.empty() ? 0 : messages.front().log_time;
  int64_t played = 0, refused = 0;
  dds::RawSample sample;
  for (const auto& msg : messages) {
    if (ShutdownRequested()) break;
    auto it = writers.find(msg.channel);
    if (it == writers.end()) continue;
    // The recorded spacing, scaled by --rate.
    const auto due = start + std::chrono::nanoseconds(static_cast<int64_t>((msg.log_time - t0) / o.rate));
    std::this_thread::sleep_until(due);
    sample.bytes = msg.data;
    if (it->second->Write(sample)) {
      ++played;
    } else {
      ++refused;
    }
  }
  for (auto& [id, w] : writers) w->WaitForAcknowledgments(std::chrono::seconds(5));
  std::cerr << "mnemo play: " << played << " messages played"
            << (refused ? ", " + std::to_string(refused) + " refused by DDS" : "") << "\n";
  return refused ? 1 : 0;
}

}  // namespace

void AddPlayCommand(CLI::App& app, int* exit_code) {
  auto p = std::make_shared<PlayOptions>();
  auto* play = app.add_subcommand("play", "publish a recording's messages again, with their recorded timing");
  play->add_option("file", p->in, "the .mcap file")->required()->check(CLI::ExistingFile);
  play->add_option("--rate", p->rate, "speed factor (2: twice as fast)")->capture_default_str();
  play->add_option("--topic", p->topics, "play only this topic (repeat)");
  play->add_option("--wait-readers", p->wait_readers_s,
                   "before playing, wait up to this long (in all, seconds) for a reader on each topic (volatile topics "
                   "lose what is written before a reader matched)");
  AddDdsOptions(*play, &p->dds);
  play->callback([p, exit_code] { *exit_code = Play(*p); });
}

}  // namespace mnemo::tools
