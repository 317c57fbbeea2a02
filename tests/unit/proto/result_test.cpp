#include "grasp/proto/result.hpp"
#include "grasp/proto/scene.hpp"

#include <gtest/gtest.h>

namespace grasp {
namespace {

Result<int> parse_positive(int v) {
  if (v <= 0) return make_error(ErrorCode::kInvalidArgument, "v: must be > 0, got " + std::to_string(v));
  return v;
}

TEST(Result, CarriesValueOnSuccess) {
  auto r = parse_positive(3);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r, 3);
}

TEST(Result, CarriesCodeAndMessageOnError) {
  auto r = parse_positive(-1);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(r.error().describe(), "invalid_argument: v: must be > 0, got -1");
}

TEST(CameraId, RoundTripsThroughText) {
  for (CameraId id : {CameraId::kEffector, CameraId::kShelf}) {
    CameraId parsed{};
    ASSERT_TRUE(parse_camera_id(to_string(id), parsed));
    EXPECT_EQ(parsed, id);
  }
  CameraId ignored{};
  EXPECT_FALSE(parse_camera_id("wrist", ignored));
}

TEST(Box, CornersFollowCentreFormat) {
  constexpr Box b{0.5, 0.4, 0.2, 0.1};
  EXPECT_DOUBLE_EQ(b.x_min(), 0.4);
  EXPECT_DOUBLE_EQ(b.x_max(), 0.6);
  EXPECT_DOUBLE_EQ(b.y_min(), 0.35);
  EXPECT_DOUBLE_EQ(b.y_max(), 0.45);
}

}  // namespace
}  // namespace grasp
