// A Fast DDS participant that is not mnemo: default QoS and transports, no mnemo type
// registered, nothing but a discovery listener. Fast DDS 2.9 participants like this one crashed
// while discovering endpoints that carried XTypes TypeInformation (Fast-DDS#3296); the suite runs
// it beside a real stack to check mnemo never again sends what breaks a peer.
//
//   bare_participant DOMAIN WRITERS SECONDS
// prints "mnemo-ready", then, once it discovered WRITERS remote writers or SECONDS passed, one
// JSON line {"writers", "readers", "with_type_information", "with_type_object", "topics"} and
// exits 0.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <set>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
using eprosima::fastrtps::rtps::WriterDiscoveryInfo;

class Listener : public DomainParticipantListener {
 public:
  void on_publisher_discovery(DomainParticipant*, WriterDiscoveryInfo&& info) override {
    if (info.status != WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    std::lock_guard<std::mutex> lock(m);
    ++writers;
    if (info.info.has_type_information()) ++with_type_information;
    if (info.info.has_type()) ++with_type_object;
    topics.insert(info.info.topicName().to_string());
    cv.notify_all();
  }
  void on_subscriber_discovery(DomainParticipant*, ReaderDiscoveryInfo&& info) override {
    if (info.status != ReaderDiscoveryInfo::DISCOVERED_READER) return;
    std::lock_guard<std::mutex> lock(m);
    ++readers;
    if (info.info.has_type_information()) ++with_type_information;
    if (info.info.has_type()) ++with_type_object;
  }
  std::mutex m;
  std::condition_variable cv;
  int writers = 0, readers = 0, with_type_information = 0, with_type_object = 0;
  std::set<std::string> topics;
};

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: bare_participant DOMAIN WRITERS SECONDS\n");
    return 2;
  }
  const int domain = std::atoi(argv[1]);
  const int want = std::atoi(argv[2]);
  const int seconds = std::atoi(argv[3]);
  Listener listener;
  DomainParticipantQos qos = PARTICIPANT_QOS_DEFAULT;
  qos.name("bare fast dds participant");
  auto* p = DomainParticipantFactory::get_instance()->create_participant(domain, qos, &listener, StatusMask::none());
  if (!p) {
    std::fprintf(stderr, "bare_participant: no participant on domain %d\n", domain);
    return 1;
  }
  std::printf("mnemo-ready\n");
  std::fflush(stdout);
  {
    std::unique_lock<std::mutex> lock(listener.m);
    listener.cv.wait_for(lock, std::chrono::seconds(seconds), [&] { return listener.writers >= want; });
    std::string topics;
    for (const auto& t : listener.topics) topics += (topics.empty() ? "\"" : ",\"") + t + "\"";
    std::printf("{\"writers\": %d, \"readers\": %d, \"with_type_information\": %d, \"with_type_object\": %d, "
                "\"topics\": [%s]}\n",
                listener.writers, listener.readers, listener.with_type_information, listener.with_type_object,
                topics.c_str());
    std::fflush(stdout);
  }
  p->set_listener(nullptr);
  DomainParticipantFactory::get_instance()->delete_participant(p);
  return 0;
}
