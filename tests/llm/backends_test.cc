// The three model backends against the fake server: the llm likelihood (LLM-LSP), the llm program
// planner (Octopus), the vlm op proposer (EPM). Each on its happy path and on every fault the
// server can make. These check the protocol and the fault handling, never a model's quality.
#include <gtest/gtest.h>

#include <cmath>

#include "fake_llm.h"
#include "llm_planner.h"
#include "planning/llm_likelihood.h"
#include "vlm_proposer.h"

namespace mnemo {
namespace {

using nlohmann::json;

std::shared_ptr<llm::ChatClient> ClientFor(const test::FakeLlmServer& s, double timeout_s = 5) {
  llm::ClientOptions o;
  o.endpoint = s.url();
  o.model = "fake";
  o.backoff_s = 0.01;
  o.max_retries = 1;
  o.timeout_s = timeout_s;
  std::string error;
  std::shared_ptr<llm::ChatClient> c = llm::ChatClient::Create(o, &error);
  EXPECT_TRUE(c) << error;
  return c;
}

std::string LastUserText(const json& request) {
  const json& m = request["messages"].back();
  return m["content"].is_string() ? m["content"].get<std::string>() : test::RequestText(request);
}

// ---- llm likelihood ----

TEST(LlmLikelihood, AsksThePapersQuestionOncePerTypeTriple) {
  test::FakeLlmServer s;
  std::string error;
  ASSERT_TRUE(s.Start(json::parse(R"js([{"contains": "the fridge in the kitchen contains a apple", "replies": [{"content": "80%"}]},
                                      {"contains": "the countertop in the kitchen contains a apple", "replies": [{"content": "\"15%\""}]}])js"),
                      0, &error));
  auto shared = planning::LlmLikelihood::MakeShared(ClientFor(s), {});
  planning::LlmLikelihood p(shared, std::make_shared<planning::UniformLikelihood>(0.1));
  EXPECT_DOUBLE_EQ(p.P("kitchen", "Fridge", "Apple"), 0.8);
  EXPECT_DOUBLE_EQ(p.P("kitchen", "CounterTop", "Apple"), 0.15);
  EXPECT_DOUBLE_EQ(p.P("kitchen", "Fridge", "Apple"), 0.8);
  ASSERT_EQ(s.requests().size(), 2u);  // the third was answered from the provider's cache
  const std::string system = s.requests()[0]["messages"][0]["content"];
  EXPECT_NE(system.find("estimate the probability (a value between 0% and 100%)"), std::string::npos);
  EXPECT_NE(LastUserText(s.requests()[0]).find("What is the likelihood that the fridge in the kitchen contains a apple?"), std::string::npos);
  // A provider for the next policy shares the answers.
  planning::LlmLikelihood next(shared, std::make_shared<planning::UniformLikelihood>(0.5));
  EXPECT_DOUBLE_EQ(next.P("kitchen", "Fridge", "Apple"), 0.8);
  EXPECT_EQ(s.requests().size(), 2u);
}

TEST(LlmLikelihood, TheYesNoFormReadsTheFirstTokensLogprobs) {
  test::FakeLlmServer s;
  std::string error;
  ASSERT_TRUE(s.Start(json::parse(R"js([{"contains": "Is it likely", "replies": [{"content": "Yes",
      "logprobs": [{"token": "Yes", "logprob": -0.2231435513}, {"token": " no", "logprob": -1.6094379124}, {"token": "Maybe", "logprob": -3}]}]}])js"),
                      0, &error));
  planning::LlmLikelihood p(planning::LlmLikelihood::MakeShared(ClientFor(s), {true, 30}), std::make_shared<planning::UniformLikelihood>(0.1));
  EXPECT_NEAR(p.P("bedroom", "Dresser", "Book"), 0.8, 1e-6);  // 0.8 / (0.8 + 0.2)
  const json req = s.requests().at(0);
  EXPECT_EQ(req["logprobs"], true);
  EXPECT_GT(req["top_logprobs"].get<int>(), 0);
  EXPECT_EQ(req["max_tokens"], 1);
}

TEST(LlmLikelihood, FallsBackToTheLearnedModelWhenTheEndpointFailsAndCoolsDown) {
  test::FakeLlmServer s;
  std::string error;
  ASSERT_TRUE(s.Start(json::parse(R"js([{"contains": "likelihood", "replies": [{"status": 500}]}])js"), 0, &error));
  auto learned = std::make_shared<planning::LearnedLikelihood>();
  for (int i = 0; i < 8; ++i) learned->Observe("kitchen", "Fridge", "Apple", true);
  auto shared = planning::LlmLikelihood::MakeShared(ClientFor(s), {false, 60});
  planning::LlmLikelihood p(shared, learned);
  EXPECT_DOUBLE_EQ(p.P("kitchen", "Fridge", "Apple"), learned->P("kitchen", "Fridge", "Apple"));
  const size_t asked = s.requests().size();
  EXPECT_EQ(asked, 2u);  // 1 + max_retries
  // Down: the next queries go straight to the fallback, no request, no timeout each.
  EXPECT_DOUBLE_EQ(p.P("kitchen", "Sink", "Apple"), learned->P("kitchen", "Sink", "Apple"));
  EXPECT_EQ(s.requests().size(), asked);
  EXPECT_EQ(shared->fallbacks.load(), 2);
}

TEST(LlmLikelihood, AReplyWithoutAProbabilityFallsBackAndIsCounted) {
  test::FakeLlmServer s;
  std::string error;
  ASSERT_TRUE(s.Start(json::parse(R"js([{"contains": "likelihood", "replies": [{"content": "It depends on the household."}]}])js"), 0, &error));
  auto shared = planning::LlmLikelihood::MakeShared(ClientFor(s), {});
  planning::LlmLikelihood p(shared, std::make_shared<planning::UniformLikelihood>(0.07));
  EXPECT_DOUBLE_EQ(p.P("kitchen", "Fridge", "Apple"), 0.07);
  EXPECT_EQ(shared->unparsable.load(), 1);
  EXPECT_DOUBLE_EQ(p.P("kitchen", "Fridge", "Apple"), 0.07);
  EXPECT_EQ(s.requests().size(), 1u);  // the same question is not asked again
}

// ---- llm program planner ----

class LlmPlannerTest : public ::testing::Test {
 protected:
  LlmPlannerTest()
      : grid_(Eigen::Vector2d(0, 0), 0.05, 160, 80),
        map_(grid_,
             {{"counter_top_1", "CounterTop", "kitchen", Eigen::AlignedBox3d(Eigen::Vector3d(0.5, 0.5, 0), Eigen::Vector3d(1.5, 1.1, 0.9)), false},
              {"fridge_1", "Fridge", "kitchen", Eigen::AlignedBox3d(Eigen::Vector3d(6.0, 0.5, 0), Eigen::Vector3d(7.0, 1.2, 1.8)), true},
              {"dining_table_1", "DiningTable", "kitchen", Eigen::AlignedBox3d(Eigen::Vector3d(3.5, 2.5, 0), Eigen::Vector3d(4.5, 3.5, 0.8)), false}},
             Eigen::Vector2d(4, 1.8)) {}
  void Serve(const char* script) {
    std::string error;
    ASSERT_TRUE(server_.Start(json::parse(script), 0, &error)) << error;
  }
  std::unique_ptr<planner::LlmPlanner> Planner() {
    std::vector<planning::PromptFurniture> house = {
        {"counter_top_1", "room_0", "kitchen"}, {"fridge_1", "room_0", "kitchen"}, {"dining_table_1", "room_0", "kitchen"}};
    auto p = std::make_unique<planner::LlmPlanner>(map_, house, ClientFor(server_), "Put an apple on the dining table.");
    p->Reset({{"on", "Apple", "DiningTable", false}});
    return p;
  }
  planner::MemoryView Apple(const std::string& relation, const std::string& target, EntityState state = EntityState::kNone) {
    planner::MemoryView m;
    m.objects.push_back({"apple_5", "Apple", Eigen::Vector3d(6.5, 0.8, 1.0), state, relation, target});
    return m;
  }
  geometry::OccupancyGrid grid_;
  planning::ReceptacleMap map_;
  test::FakeLlmServer server_;
};

TEST_F(LlmPlannerTest, TheReplyBecomesAStepWithItsTargetStateAndResolvedNames) {
  Serve(R"js([{"contains": "Previous steps: none.", "replies": [{"content": "```\nnavigate(\"Fridge 1\"); open(\"fridge_1\")\n```"}]}])js");
  auto p = Planner();
  const planner::Step s = p->Next({}, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(s.kind, planning::StepKind::kLlm) << p->last_reason();
  EXPECT_EQ(planning::FormatCalls(s.calls), "navigate(\"fridge_1\"); open(\"fridge_1\")");
  EXPECT_EQ(planning::FormatTarget(s.target), "at(fridge_1); open(fridge_1)");
  ASSERT_TRUE(s.calls[0].target_position);
  const std::string prompt = LastUserText(server_.requests().at(0));
  EXPECT_NE(prompt.find("House:\n- room_0 (kitchen): counter_top_1, fridge_1, dining_table_1"), std::string::npos) << prompt;
  EXPECT_NE(prompt.find("Memory: nothing seen yet."), std::string::npos);
  EXPECT_NE(prompt.find("Task: Put an apple on the dining table."), std::string::npos);
  EXPECT_EQ(server_.requests()[0]["messages"][0]["content"], planning::PlannerSystemPrompt());
}

TEST_F(LlmPlannerTest, PreviousStepsAndTheirErrorsAreInTheNextPrompt) {
  Serve(R"js([{"contains": "failed: the gripper slipped", "replies": [{"content": "Program: pick(\"apple_5\")\nTarget: holding(apple_5)"}]},
            {"contains": "Previous steps: none.", "replies": [{"content": "navigate(\"apple_5\"); pick(\"apple_5\")"}]}])js");
  auto p = Planner();
  const auto m = Apple("in", "fridge_1");
  const planner::Step s1 = p->Next(m, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(s1.kind, planning::StepKind::kLlm);
  EXPECT_EQ(planning::FormatTarget(s1.target), "at(apple_5); holding(apple_5)");
  p->OnResult(s1, false, FailureCause::kNotFound, "the gripper slipped");
  const planner::Step s2 = p->Next(m, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(s2.kind, planning::StepKind::kLlm) << p->last_reason();
  EXPECT_EQ(planning::FormatCalls(s2.calls), "pick(\"apple_5\")");
  EXPECT_EQ(planning::FormatTarget(s2.target), "holding(apple_5)");  // the reply's own Target line
  const std::string prompt = LastUserText(server_.requests().at(1));
  EXPECT_NE(prompt.find("- fridge_1: Apple apple_5 (in);"), std::string::npos) << prompt;
  EXPECT_NE(prompt.find("0. navigate(\"apple_5\"); pick(\"apple_5\") -> failed: the gripper slipped"), std::string::npos) << prompt;
}

TEST_F(LlmPlannerTest, ABadReplyIsSentBackOnceWithTheParseError) {
  Serve(R"js([{"contains": "cannot be executed", "replies": [{"content": "navigate(\"fridge_1\")"}]},
            {"contains": "Task:", "replies": [{"content": "I would look in the fridge first."}]}])js");
  auto p = Planner();
  const planner::Step s = p->Next({}, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(s.kind, planning::StepKind::kLlm) << p->last_reason();
  EXPECT_EQ(planning::FormatCalls(s.calls), "navigate(\"fridge_1\")");
  ASSERT_EQ(server_.requests().size(), 2u);
  const json second = server_.requests()[1]["messages"];
  ASSERT_EQ(second.size(), 4u);  // system, prompt, the bad answer, the error
  EXPECT_EQ(second[2]["role"], "assistant");
  EXPECT_EQ(second[2]["content"], "I would look in the fridge first.");
  EXPECT_NE(second[3]["content"].get<std::string>().find("cannot be executed: "), std::string::npos);
  EXPECT_EQ(p->counts().reprompts, 1);
}

TEST_F(LlmPlannerTest, TwoBadRepliesFailTheStepWithTheReasonAndTheNextPromptShowsIt) {
  Serve(R"js([{"contains": "not a valid program", "replies": [{"content": "navigate(\"counter_top_1\")"}]},
            {"contains": "Task:", "replies": [{"content": "teleport(\"fridge_1\")"}]}])js");
  auto p = Planner();
  const planner::Step s = p->Next({}, Eigen::Vector2d(4, 1.8));
  ASSERT_EQ(s.kind, planning::StepKind::kLlm) << p->last_reason();
  EXPECT_EQ(planning::FormatCalls(s.calls), "navigate(\"counter_top_1\")");
  EXPECT_EQ(p->counts().rejected_steps, 1);
  EXPECT_EQ(p->steps(), 2);  // the rejected step counts against the budget
  ASSERT_EQ(server_.requests().size(), 3u);
  const std::string prompt = LastUserText(server_.requests()[2]);
  EXPECT_NE(prompt.find("0. teleport(\"fridge_1\") -> failed: not a valid program: "), std::string::npos) << prompt;
}

TEST_F(LlmPlannerTest, AModelThatNeverAnswersAProgramEndsTheTaskWithTheReason) {
  Serve(R"js([{"contains": "Task:", "replies": [{"content": "Sorry, I cannot help with that."}]}])js");
  auto p = Planner();
  const planner::Step s = p->Next({}, Eigen::Vector2d(4, 1.8));
  EXPECT_EQ(s.kind, planning::StepKind::kDone);
  EXPECT_TRUE(p->done());
  EXPECT_NE(p->last_reason().find("gave up after 6 failed steps: the model's program was rejected"), std::string::npos) << p->last_reason();
}

TEST_F(LlmPlannerTest, AnEndpointFailureEndsTheTaskWithTheReason) {
  Serve(R"js([{"contains": "Task:", "replies": [{"status": 503}]}])js");
  auto p = Planner();
  const planner::Step s = p->Next({}, Eigen::Vector2d(4, 1.8));
  EXPECT_EQ(s.kind, planning::StepKind::kDone);
  EXPECT_NE(p->last_reason().find("model endpoint failed: "), std::string::npos) << p->last_reason();
  EXPECT_NE(p->last_reason().find("HTTP 503"), std::string::npos) << p->last_reason();
  EXPECT_EQ(p->counts().endpoint_failures, 1);
}

TEST_F(LlmPlannerTest, DoneIsBelievedOnlyWhenTheMemoryShowsTheGoals) {
  Serve(R"js([{"contains": "Task:", "replies": [{"content": "done()"}]}])js");
  auto p = Planner();
  p->Next(Apple("in", "fridge_1"), Eigen::Vector2d(4, 1.8));
  EXPECT_EQ(p->last_reason(), "the model declared the task done");
  auto q = Planner();
  q->Next(Apple("on", "dining_table_1"), Eigen::Vector2d(4, 1.8));
  EXPECT_EQ(q->last_reason(), "goals hold");
}

// ---- vlm op proposer ----

class VlmTest : public ::testing::Test {
 protected:
  VlmTest() : depth_(64 * 48, 2000), rgb_(64 * 48 * 3, 128) {
    frame_.width = 64;
    frame_.height = 48;
    frame_.fx = frame_.fy = 50;
    frame_.cx = 32;
    frame_.cy = 24;
    frame_.depth = depth_.data();
    frame_.seq = 7;
    for (int v = 40; v < 48; ++v)
      for (int u = 0; u < 8; ++u) depth_[v * 64 + u] = 0;  // a hole: no valid depth there
    memory::Furniture f;
    f.id = "counter_top_1";
    f.type = "CounterTop";
    f.box = Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, 1.5), Eigen::Vector3d(1, 1, 2.5));
    memory_.Reset({f});
  }
  memory::VlmResult Run(const char* script, memory::FrameReport* report) {
    std::string error;
    EXPECT_TRUE(server_.Start(json::parse(script), 0, &error)) << error;
    memory::VlmProposer vlm(ClientFor(server_), {});
    return vlm.ProcessFrame(&memory_, frame_, rgb_.data(), {{"Mug", 0.9f, 28, 20, 36, 28, 1}}, report);
  }
  std::vector<uint16_t> depth_;
  std::vector<uint8_t> rgb_;
  memory::FrameView frame_;
  memory::Memory memory_;
  test::FakeLlmServer server_;
};

TEST_F(VlmTest, TheModelsOpsAreAppliedAtTheirDepthAndRefined) {
  memory::FrameReport report;
  const auto r = Run(R"js([{"contains": "Memory:", "replies": [{"content": "Add (32,24):Mug, on counter_top_1"}]}])js", &report);
  ASSERT_TRUE(r.asked);
  ASSERT_FALSE(r.rejected) << r.error;
  ASSERT_FALSE(r.endpoint_failed) << r.error;
  ASSERT_EQ(report.ops.size(), 1u);
  const memory::Entity* e = memory_.Find(report.ops[0].id);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->category, "Mug");
  EXPECT_EQ(e->target, "counter_top_1");
  EXPECT_NEAR(e->centroid.z(), 2.0, 0.02);  // the depth at (32,24), camera = world
  EXPECT_NEAR(e->centroid.x(), 0.0, 0.05);
  const json req = server_.requests().at(0);
  const json& content = req["messages"][1]["content"];
  ASSERT_TRUE(content.is_array());
  EXPECT_EQ(content[0]["type"], "image_url");
  EXPECT_EQ(content[0]["image_url"]["url"].get<std::string>().rfind("data:image/jpeg;base64,/9j/", 0), 0u);  // a JPEG
  const std::string text = content[1]["text"];
  EXPECT_NE(text.find("1: counter_top_1 (0.00, 0.00, 2.00): CounterTop"), std::string::npos) << text;
  EXPECT_NE(text.find("- Mug box (28,20)-(36,28)"), std::string::npos) << text;
  EXPECT_NE(text.find("Image: 64x48 pixels."), std::string::npos) << text;
}

TEST_F(VlmTest, AMalformedReplyChangesNothingAndSaysWhy) {
  memory::FrameReport report;
  const uint64_t v0 = memory_.version();
  const auto r = Run(R"js([{"contains": "Memory:", "replies": [{"content": "Add (32,24):Mug\nI also see a lamp somewhere"}]}])js", &report);
  EXPECT_TRUE(r.rejected);
  EXPECT_NE(r.error.find("line 2"), std::string::npos) << r.error;
  EXPECT_EQ(memory_.version(), v0);
  EXPECT_EQ(memory_.entities().size(), 1u);
  EXPECT_TRUE(report.ops.empty());
}

TEST_F(VlmTest, APixelWithoutDepthOrOffTheImageRejectsTheWholeBatch) {
  memory::FrameReport report;
  auto r = Run(R"js([{"contains": "Memory:", "replies": [{"content": "Add (32,24):Mug\nAdd (3,45):Bowl"}]}])js", &report);
  EXPECT_TRUE(r.rejected);
  EXPECT_EQ(memory_.entities().size(), 1u) << "the valid first op must not be applied alone";
  server_.Stop();
  test::FakeLlmServer other;
  std::string error;
  ASSERT_TRUE(other.Start(json::parse(R"js([{"contains": "Memory:", "replies": [{"content": "Add (640,24):Mug"}]}])js"), 0, &error));
  memory::VlmProposer vlm(ClientFor(other), {});
  r = vlm.ProcessFrame(&memory_, frame_, rgb_.data(), {}, &report);
  EXPECT_TRUE(r.rejected);
  EXPECT_EQ(memory_.entities().size(), 1u);
}

TEST_F(VlmTest, AnEndpointFailureChangesNothing) {
  memory::FrameReport report;
  const auto r = Run(R"js([{"contains": "Memory:", "replies": [{"status": 429}]}])js", &report);
  EXPECT_TRUE(r.endpoint_failed);
  EXPECT_NE(r.error.find("HTTP 429"), std::string::npos) << r.error;
  EXPECT_EQ(memory_.entities().size(), 1u);
}

TEST_F(VlmTest, EveryNthFrameOnly) {
  std::string error;
  ASSERT_TRUE(server_.Start(json::parse(R"js([{"contains": "Memory:", "replies": [{"content": "No updates"}]}])js"), 0, &error));
  memory::VlmOptions o;
  o.every_frames = 3;
  memory::VlmProposer vlm(ClientFor(server_), o);
  memory::FrameReport report;
  int asked = 0;
  for (int i = 0; i < 6; ++i) asked += vlm.ProcessFrame(&memory_, frame_, rgb_.data(), {}, &report).asked ? 1 : 0;
  EXPECT_EQ(asked, 2);
  EXPECT_EQ(server_.requests().size(), 2u);
}

// ---- every fault, every backend ----

struct Fault {
  const char* name;
  const char* reply;  // one recorded reply, repeated
};

void PrintTo(const Fault& f, std::ostream* os) { *os << f.name; }

class EveryFault : public ::testing::TestWithParam<Fault> {};

TEST_P(EveryFault, EachBackendFailsSafelyAndSaysWhy) {
  test::FakeLlmServer s;
  std::string error;
  const json reply = json::parse(GetParam().reply);
  ASSERT_TRUE(s.Start(json::array({{{"contains", ""}, {"replies", json::array({reply})}}}), 0, &error)) << error;
  auto client = ClientFor(s, 0.3);
  // llm likelihood: the fallback answers.
  auto shared = planning::LlmLikelihood::MakeShared(client, {});
  planning::LlmLikelihood p(shared, std::make_shared<planning::UniformLikelihood>(0.123));
  EXPECT_DOUBLE_EQ(p.P("kitchen", "Fridge", "Apple"), 0.123);
  EXPECT_EQ(shared->fallbacks.load(), 1);
  // llm planner: the task ends with the endpoint's error, nothing is executed.
  geometry::OccupancyGrid grid(Eigen::Vector2d(0, 0), 0.05, 80, 80);
  planning::ReceptacleMap map(grid, {{"table_1", "DiningTable", "kitchen", Eigen::AlignedBox3d(Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(2, 2, 0.8)), false}},
                              Eigen::Vector2d(3, 3));
  planner::LlmPlanner planner(map, {{"table_1", "room_0", "kitchen"}}, client, "Find an apple.");
  planner.Reset({{"found", "Apple", "", false}});
  const planner::Step step = planner.Next({}, Eigen::Vector2d(3, 3));
  EXPECT_EQ(step.kind, planning::StepKind::kDone);
  EXPECT_NE(planner.last_reason().find("model endpoint failed: "), std::string::npos) << planner.last_reason();
  // vlm: the frame gets no ops, the memory is unchanged.
  std::vector<uint16_t> depth(32 * 24, 1500);
  std::vector<uint8_t> rgb(32 * 24 * 3, 90);
  memory::FrameView frame;
  frame.width = 32;
  frame.height = 24;
  frame.fx = frame.fy = 30;
  frame.cx = 16;
  frame.cy = 12;
  frame.depth = depth.data();
  memory::Memory m;
  m.Reset({});
  memory::VlmProposer vlm(client, {});
  memory::FrameReport report;
  const auto r = vlm.ProcessFrame(&m, frame, rgb.data(), {}, &report);
  EXPECT_TRUE(r.endpoint_failed) << GetParam().name;
  EXPECT_FALSE(r.error.empty());
  EXPECT_TRUE(report.ops.empty());
  EXPECT_EQ(m.version(), 0u);
  EXPECT_EQ(client->stats().failures, 3);
}

INSTANTIATE_TEST_SUITE_P(
    Faults, EveryFault,
    ::testing::Values(Fault{"timeout", R"js({"delay_s": 1.0, "content": "late"})js"}, Fault{"http429", R"js({"status": 429, "retry_after": 0})js"},
                      Fault{"http500", R"js({"status": 500})js"}, Fault{"malformed_json", R"js({"raw": "{\"choices\": [ oops"})js"},
                      Fault{"no_choices", R"js({"raw": "{\"object\": \"error\"}"})js"}),
    [](const ::testing::TestParamInfo<Fault>& fault) { return std::string(fault.param.name); });

}  // namespace
}  // namespace mnemo
