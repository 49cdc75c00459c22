// The chat-completions client against the fake server: happy path, every fault, the cache, the
// key's secrecy, the concurrency limit. Protocol and fault handling only, never model quality.
#include "llm/chat_client.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "fake_llm.h"
#include "mnemo/config/llm.pb.h"

namespace mnemo::llm {
namespace {

using nlohmann::json;

struct Fixture {
  explicit Fixture(const json& script) {
    std::string error;
    EXPECT_TRUE(server.Start(script, 0, &error)) << error;
  }
  std::unique_ptr<ChatClient> Client(ClientOptions o = {}) {
    o.endpoint = server.url();
    if (o.model.empty()) o.model = "test-model";
    std::string error;
    auto c = ChatClient::Create(o, &error);
    EXPECT_TRUE(c) << error;
    return c;
  }
  test::FakeLlmServer server;
};

Request Ask(const std::string& text) {
  Request r;
  r.messages.push_back(Message::Text("system", "be brief"));
  r.messages.push_back(Message::Text("user", text));
  return r;
}

ClientOptions Fast() {
  ClientOptions o;
  o.backoff_s = 0.01;
  o.timeout_s = 5;
  return o;
}

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/" + name + "_" + std::to_string(getpid()) + "_" +
         std::to_string(std::chrono::steady_clock::now().time_since_epoch().count());
}

TEST(ChatClient, SendsTheChatCompletionsRequestAndReadsTheReply) {
  Fixture f(json::parse(R"js([{"contains": "hello", "replies": [{"content": "hi there"}]}])js"));
  ClientOptions o = Fast();
  o.api_key = "sk-test-123";
  o.max_tokens = 17;
  auto c = f.Client(o);
  const Reply r = c->Complete(Ask("hello"));
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.content, "hi there");
  EXPECT_FALSE(r.cached);
  EXPECT_EQ(r.attempts, 1);
  EXPECT_GT(r.prompt_tokens, 0);
  EXPECT_GT(r.completion_tokens, 0);
  const auto reqs = f.server.requests();
  ASSERT_EQ(reqs.size(), 1u);
  EXPECT_EQ(reqs[0]["model"], "test-model");
  EXPECT_EQ(reqs[0]["max_tokens"], 17);
  EXPECT_EQ(reqs[0]["messages"][0]["role"], "system");
  EXPECT_EQ(reqs[0]["messages"][1]["content"], "hello");
  EXPECT_EQ(f.server.authorizations()[0], "Bearer sk-test-123");
  const Stats s = c->stats();
  EXPECT_EQ(s.calls, 1);
  EXPECT_EQ(s.failures, 0);
  EXPECT_EQ(s.prompt_tokens, r.prompt_tokens);
  EXPECT_GT(s.latency_p50_s, 0);
}

TEST(ChatClient, SendsImagesAsBase64JpegDataUrls) {
  Fixture f(json::parse(R"js([{"contains": "what is this", "replies": [{"content": "a mug"}]}])js"));
  auto c = f.Client(Fast());
  Request r;
  Message m{"user", {{"", std::string("\xff\xd8\xff\xe0jpeg", 8)}, {"what is this", ""}}};
  r.messages.push_back(m);
  ASSERT_TRUE(c->Complete(r).ok);
  const json content = f.server.requests()[0]["messages"][0]["content"];
  ASSERT_TRUE(content.is_array());
  EXPECT_EQ(content[0]["type"], "image_url");
  EXPECT_EQ(content[0]["image_url"]["url"], "data:image/jpeg;base64," + Base64(std::string("\xff\xd8\xff\xe0jpeg", 8)));
  EXPECT_EQ(content[1]["type"], "text");
  EXPECT_EQ(content[1]["text"], "what is this");
}

TEST(ChatClient, RetriesAfter429And500WithBackoffThenSucceeds) {
  Fixture f(json::parse(R"js([{"contains": "q", "replies": [{"status": 429, "retry_after": 0}, {"status": 500}, {"content": "ok"}]}])js"));
  auto c = f.Client(Fast());
  const Reply r = c->Complete(Ask("q"));
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.content, "ok");
  EXPECT_EQ(r.attempts, 3);
  EXPECT_EQ(c->stats().retries, 2);
  EXPECT_EQ(f.server.requests().size(), 3u);
}

TEST(ChatClient, GivesUpAfterMaxRetriesNamingTheStatus) {
  Fixture f(json::parse(R"js([{"contains": "q", "replies": [{"status": 500}]}])js"));
  ClientOptions o = Fast();
  o.max_retries = 2;
  auto c = f.Client(o);
  const Reply r = c->Complete(Ask("q"));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("HTTP 500"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("after 3 attempts"), std::string::npos) << r.error;
  EXPECT_EQ(f.server.requests().size(), 3u);  // bounded: 1 + max_retries
  EXPECT_EQ(c->stats().failures, 1);
}

TEST(ChatClient, AClientErrorIsFinal) {
  Fixture f(json::parse(R"js([{"contains": "q", "replies": [{"status": 400}]}])js"));
  auto c = f.Client(Fast());
  const Reply r = c->Complete(Ask("q"));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("HTTP 400"), std::string::npos);
  EXPECT_EQ(f.server.requests().size(), 1u);
}

TEST(ChatClient, TimesOutOnASlowServer) {
  Fixture f(json::parse(R"js([{"contains": "q", "replies": [{"delay_s": 1.5, "content": "late"}]}])js"));
  ClientOptions o = Fast();
  o.timeout_s = 0.3;
  o.max_retries = 1;
  auto c = f.Client(o);
  const auto t0 = std::chrono::steady_clock::now();
  const Reply r = c->Complete(Ask("q"));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.attempts, 2);
  EXPECT_LT(s, 1.4) << "the timeout did not cut the wait";  // two 0.3 s attempts, not 1.5 s each
}

TEST(ChatClient, MalformedJsonAndMissingChoicesAreErrorsNotCrashes) {
  Fixture f(json::parse(R"js([{"contains": "bad json", "replies": [{"raw": "{\"choices\": [ oops"}]},
                            {"contains": "no choices", "replies": [{"raw": "{\"id\": \"x\"}"}]},
                            {"contains": "not text", "replies": [{"raw": "{\"choices\": [{\"message\": {\"content\": 42}}]}"}]}])js"));
  auto c = f.Client(Fast());
  const Reply a = c->Complete(Ask("bad json")), b = c->Complete(Ask("no choices")), d = c->Complete(Ask("not text"));
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.error.find("not JSON"), std::string::npos) << a.error;
  EXPECT_FALSE(b.ok);
  EXPECT_NE(b.error.find("no choices"), std::string::npos) << b.error;
  EXPECT_FALSE(d.ok);
  EXPECT_EQ(f.server.requests().size(), 3u);  // a server answering 200 with garbage is not asked again
}

TEST(ChatClient, TheKeyNeverAppearsInAnError) {
  Fixture f(json::parse(R"js([{"contains": "q", "replies": [{"status": 401, "echo_authorization": true}]}])js"));
  ClientOptions o = Fast();
  o.api_key = "sk-secret-XYZ";
  auto c = f.Client(o);
  const Reply r = c->Complete(Ask("q"));
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error.find("sk-secret-XYZ"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("<key>"), std::string::npos) << "the server did echo it: " << r.error;
}

TEST(ChatClient, ARefusedConnectionIsRetriedThenReported) {
  int port;
  {
    test::FakeLlmServer s;
    std::string error;
    ASSERT_TRUE(s.Start(json::array(), 0, &error));
    port = s.port();
  }  // stopped: nothing listens there now
  ClientOptions o = Fast();
  o.endpoint = "http://127.0.0.1:" + std::to_string(port) + "/v1";
  o.model = "m";
  o.max_retries = 1;
  std::string error;
  auto c = ChatClient::Create(o, &error);
  ASSERT_TRUE(c) << error;
  const Reply r = c->Complete(Ask("q"));
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.attempts, 2);
  EXPECT_NE(r.error.find("127.0.0.1"), std::string::npos) << r.error;
}

TEST(ChatClient, TheCacheAnswersARerunWithoutARequest) {
  Fixture f(json::parse(R"js([{"contains": "q", "replies": [{"content": "first"}, {"content": "second"}]}])js"));
  ClientOptions o = Fast();
  o.cache_file = TempPath("cache") + ".sqlite";
  {
    auto c = f.Client(o);
    EXPECT_EQ(c->Complete(Ask("q")).content, "first");
  }
  auto c = f.Client(o);  // a new process would open the same file
  const Reply r = c->Complete(Ask("q"));
  ASSERT_TRUE(r.ok);
  EXPECT_TRUE(r.cached);
  EXPECT_EQ(r.content, "first");
  EXPECT_GT(r.prompt_tokens, 0);  // usage is kept with the reply
  EXPECT_EQ(f.server.requests().size(), 1u);
  EXPECT_EQ(c->stats().cache_hits, 1);
  // Another model, or another request, is another key.
  ClientOptions other = o;
  other.model = "other-model";
  EXPECT_FALSE(f.Client(other)->Complete(Ask("q")).cached);
  EXPECT_FALSE(c->Complete(Ask("q again")).cached);
  std::remove(o.cache_file.c_str());
}

// A cache file that is not a database (a crash mid-write, another program's file) is moved aside
// and a new cache made: the client starts, asks again, and caches anew.
TEST(ChatClient, ADamagedCacheIsMovedAsideAndStartedAnew) {
  Fixture f(json::parse(R"js([{"contains": "q", "replies": [{"content": "fresh"}]}])js"));
  ClientOptions o = Fast();
  o.cache_file = TempPath("damaged_cache") + ".sqlite";
  {
    std::ofstream junk(o.cache_file, std::ios::binary);
    junk << std::string(4096, 'x');
  }
  auto c = f.Client(o);
  ASSERT_TRUE(c);
  const Reply r = c->Complete(Ask("q"));
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_FALSE(r.cached);
  EXPECT_TRUE(c->Complete(Ask("q")).cached);
  const std::string dir = o.cache_file.substr(0, o.cache_file.rfind('/'));
  const std::string base = o.cache_file.substr(o.cache_file.rfind('/') + 1);
  int aside = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(base + ".quarantined.", 0) == 0) {
      ++aside;
      std::filesystem::remove(e.path());
    }
  }
  EXPECT_EQ(aside, 1);
  std::remove(o.cache_file.c_str());
}

TEST(ChatClient, FailuresAreNotCached) {
  Fixture f(json::parse(R"js([{"contains": "q", "replies": [{"status": 400}, {"content": "now fine"}]}])js"));
  ClientOptions o = Fast();
  o.cache_file = TempPath("cache") + ".sqlite";
  auto c = f.Client(o);
  EXPECT_FALSE(c->Complete(Ask("q")).ok);
  const Reply r = c->Complete(Ask("q"));
  EXPECT_TRUE(r.ok);
  EXPECT_FALSE(r.cached);
  std::remove(o.cache_file.c_str());
}

TEST(ChatClient, AtMostMaxConcurrencyRequestsAreInFlight) {
  Fixture f(json::parse(R"js([{"contains": "q", "replies": [{"delay_s": 0.2, "content": "ok"}]}])js"));
  ClientOptions o = Fast();
  o.max_concurrency = 1;
  auto c = f.Client(o);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::thread> threads;
  for (int i = 0; i < 3; ++i) threads.emplace_back([&] { EXPECT_TRUE(c->Complete(Ask("q")).ok); });
  for (auto& t : threads) t.join();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(s, 0.6) << "three 0.2 s requests overlapped with max_concurrency 1";
}

TEST(ChatClient, SpeaksHttpsVerifyingTheServersCertificate) {
  // A private CA's self-signed certificate for 127.0.0.1, made now (openssl is a test dependency).
  const std::string dir = TempPath("tls");
  const std::string cert = dir + "_cert.pem", key = dir + "_key.pem";
  const std::string cmd = "openssl req -x509 -newkey rsa:2048 -nodes -keyout " + key + " -out " + cert +
                          " -days 1 -subj /CN=127.0.0.1 -addext subjectAltName=IP:127.0.0.1 >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  test::FakeLlmServer server;
  std::string error;
  ASSERT_TRUE(server.Start(json::parse(R"js([{"contains": "q", "replies": [{"content": "over tls"}]}])js"), 0, &error, cert, key)) << error;
  ASSERT_EQ(server.url().rfind("https://", 0), 0u);
  ClientOptions o = Fast();
  o.endpoint = server.url();
  o.model = "m";
  o.max_retries = 0;
  o.ca_cert_file = cert;
  auto trusted = ChatClient::Create(o, &error);
  ASSERT_TRUE(trusted) << error;
  const Reply r = trusted->Complete(Ask("q"));
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.content, "over tls");
  // The system's store does not know this CA: the connection is refused, not made unverified.
  o.ca_cert_file.clear();
  auto strict = ChatClient::Create(o, &error);
  ASSERT_TRUE(strict) << error;
  const Reply refused = strict->Complete(Ask("q"));
  EXPECT_FALSE(refused.ok);
  EXPECT_EQ(server.requests().size(), 1u);
  o.ca_cert_file = dir + "_missing.pem";
  EXPECT_FALSE(ChatClient::Create(o, &error));
  EXPECT_NE(error.find("ca_cert_file"), std::string::npos) << error;
  std::remove(cert.c_str());
  std::remove(key.c_str());
}

TEST(ChatClient, ConfigErrorsNameTheFieldAndTheKeyComesFromTheEnvironment) {
  config::LlmEndpoint c;
  ClientOptions o;
  std::string error;
  c.set_endpoint("ftp://x");
  c.set_model("m");
  EXPECT_FALSE(OptionsFromConfig(c, &o, &error));
  EXPECT_EQ(error.rfind("endpoint:", 0), 0u) << error;
  c.set_endpoint("http://localhost:8000/v1");
  c.set_model("");
  EXPECT_FALSE(OptionsFromConfig(c, &o, &error));
  EXPECT_EQ(error.rfind("model:", 0), 0u) << error;
  c.set_model("m");
  c.set_timeout_s(0);
  EXPECT_FALSE(OptionsFromConfig(c, &o, &error));
  EXPECT_EQ(error.rfind("timeout_s:", 0), 0u) << error;
  c.set_timeout_s(10);
  c.set_api_key_env("MNEMO_TEST_LLM_KEY");
  setenv("MNEMO_TEST_LLM_KEY", "sk-from-env", 1);
  ASSERT_TRUE(OptionsFromConfig(c, &o, &error)) << error;
  EXPECT_EQ(o.api_key, "sk-from-env");
  unsetenv("MNEMO_TEST_LLM_KEY");
}

TEST(ChatClient, Base64AndProbabilities) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_DOUBLE_EQ(*ParseProbability("25%"), 0.25);
  EXPECT_DOUBLE_EQ(*ParseProbability("\"90%\""), 0.9);
  EXPECT_DOUBLE_EQ(*ParseProbability("0.3"), 0.3);
  EXPECT_DOUBLE_EQ(*ParseProbability("About 40 percent"), 0.4);
  EXPECT_FALSE(ParseProbability("likely"));
  EXPECT_FALSE(ParseProbability("250%"));
}

}  // namespace
}  // namespace mnemo::llm
