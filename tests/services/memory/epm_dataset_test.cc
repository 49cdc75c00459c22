#include "epm_dataset.h"

#include <gtest/gtest.h>

namespace mnemo::memory {
namespace {

// One step of `r`: a program of picks (and a navigate before them), `ran` of whose calls ran; a
// step that stopped short failed with `cause` ("not_found", "out_of_reach") and, after a not-found
// pick, a close look that saw `seen` ("" nothing). The reason text says the same for a reader, and
// nothing is read from it.
void AddStep(records::EpisodeRecord* r, const std::vector<std::string>& picks, int ran, const std::string& cause,
             const std::string& seen = "") {
  auto* s = r->add_steps();
  s->set_node_id(r->steps_size() - 1);
  auto* nav = s->add_calls();
  nav->set_skill("navigate");
  nav->add_args("table_1");
  for (const auto& p : picks) {
    auto* c = s->add_calls();
    c->set_skill("pick");
    c->add_args(p);
    c->set_has_target_position(true);
  }
  s->set_has_result(true);
  s->set_calls_executed(ran);
  s->set_executed(ran == s->calls_size());
  if (!s->executed()) {
    s->set_failure_cause(cause);
    s->set_seen_instead(seen);
    s->set_failure_reason("pick: " + picks[ran - 1] + " failed (" + cause + ")" + (cause == "not_found" ? "; a close look there saw a Mug" : ""));
  }
}

TEST(EpmDataset, ACloseLookAfterAFailedPickRelabelsOrUnmasksAPhantomAndAPickConfirms) {
  records::EpisodeRecord r;
  AddStep(&r, {"mug_12"}, 1, "not_found", "Cup");
  AddStep(&r, {"apple_4"}, 1, "not_found", "");
  AddStep(&r, {"book_7"}, 2, "");
  // Out of reach says nothing about the label (whatever its text); nor does a call after the failed one.
  AddStep(&r, {"vase_9", "bowl_3"}, 1, "out_of_reach");
  // A phantom picked later after all (the robot found it on a second look) is no phantom.
  AddStep(&r, {"pen_5"}, 1, "not_found", "");
  AddStep(&r, {"pen_5"}, 2, "");
  const LabelFeedback f = LabelFeedbackOf(r);
  EXPECT_EQ(f.relabel, (std::map<uint32_t, std::string>{{12, "Cup"}}));
  EXPECT_EQ(f.phantom, (std::set<uint32_t>{4}));
  EXPECT_EQ(f.confirmed, (std::set<uint32_t>{5, 7}));
}

TEST(EpmDataset, CorrectedOpsRelabelAndDropOnlyTheEntitiesFeedbackSpokeOf) {
  LabelFeedback f;
  f.relabel[12] = "Cup";
  f.phantom.insert(4);
  std::vector<Op> ops;
  std::string error;
  ASSERT_TRUE(ParseOps("Add (10,20):Mug, on table_1\nAdd (30,40):Apple\nUpdate 8 (50,60):Book, on shelf_2\nRemove 12", &ops, &error))
      << error;
  ops[0].id = 12;  // as the memory applied them: an Add carries the id it was given
  ops[1].id = 4;
  const CorrectedOps c = CorrectOps(ops, f);
  EXPECT_EQ(c.relabelled, 1);
  EXPECT_EQ(c.dropped, 1);
  EXPECT_EQ(FormatOps(c.ops), "Add (10,20):Cup, on table_1\nUpdate 8 (50,60):Book, on shelf_2\nRemove 12");
  std::vector<Op> again;
  ASSERT_TRUE(ParseOps(FormatOps(c.ops), &again, &error)) << error;

  // A frame whose every op was a phantom's answers "No updates", which the parser reads.
  std::vector<Op> only{ops[1]};
  const CorrectedOps none = CorrectOps(only, f);
  EXPECT_EQ(FormatOps(none.ops), "No updates");
  ASSERT_TRUE(ParseOps(FormatOps(none.ops), &again, &error)) << error;
  EXPECT_EQ(CorrectOps(ops, LabelFeedback{}).relabelled, 0);
}

// The geometric proposer's pixel-less relation updates, and two ops on one entity in one frame,
// become what the op language can say: one op per entity, each with a pixel of the frame.
TEST(EpmDataset, ExpressibleOpsHaveOnePixelledOpPerEntityOrAreLeftOutCounted) {
  FrameView f;
  f.width = 640;
  f.height = 480;
  f.fx = f.fy = 500;
  f.cx = 320;
  f.cy = 240;  // camera at the origin looking along world z
  Op a{OpKind::kUpdate, 34, 81, 69, "Tomato, on sink_1"};
  Op b{OpKind::kUpdate, 34, -1, -1, "Tomato"};
  Op c{OpKind::kUpdate, 8, -1, -1, "Book, on shelf_2"};   // in front: projected
  Op d{OpKind::kUpdate, 9, -1, -1, "Vase"};               // behind the camera: left out
  Op e{OpKind::kRemove, 31, -1, -1, ""};
  const std::vector<Eigen::Vector3d> at = {{0, 0, 2}, {0, 0, 2}, {1, 0.5, 2}, {0, 0, -2}, {0, 0, 0}};
  int left_out = 0;
  const auto ops = ExpressibleOps({a, b, c, d, e}, at, f, &left_out);
  EXPECT_EQ(left_out, 1);
  EXPECT_EQ(FormatOps(ops), "Update 34 (81,69):Tomato\nUpdate 8 (570,365):Book, on shelf_2\nRemove 31");
  std::vector<Op> parsed;
  std::string error;
  EXPECT_TRUE(ParseOps(FormatOps(ops), &parsed, &error)) << error;
}

TEST(EpmDataset, EntityIdsComeFromTheNamesNumberAndFurnitureHasNone) {
  uint32_t id = 0;
  EXPECT_TRUE(EntityIdOfName("teddy_bear_27", &id));
  EXPECT_EQ(id, 27u);
  EXPECT_FALSE(EntityIdOfName("counter_top", &id));
  EXPECT_FALSE(EntityIdOfName("mug", &id));
  EXPECT_FALSE(EntityIdOfName("mug_", &id));
  EXPECT_FALSE(EntityIdOfName("mug_12345678901", &id));
}

}  // namespace
}  // namespace mnemo::memory
