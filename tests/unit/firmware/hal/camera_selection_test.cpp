// The camera selection rules (hal/camera_selection.hpp) over lists of descriptors: no libcamera.
#include <gtest/gtest.h>

#include "grasp/hal/camera_selection.hpp"

using namespace grasp::hal;
using grasp::ErrorCode;

namespace {

// The paper's setup on a Pi 4B: the PiCam v2 on the CSI port and a USB webcam, both reported
// external (UVC webcams are; the PiCam is when its device tree says so).
const CameraDescriptor kPiCam{"/base/soc/i2c0mux/i2c@1/imx219@10", "imx219", CameraLocation::kExternal, {}};
const CameraDescriptor kWebcam{
    "/base/scb/pcie@7d500000/pci@0,0/usb@0,0-1.2:1.0-046d:094c", "Brio 100", CameraLocation::kExternal, {}};
const CameraDescriptor kLaptopCam{
    "\\_SB_.PCI0.XHC_.RHUB.HS05-5:1.0-04f2:b6dd", "Integrated Camera", CameraLocation::kFront, {}};

CameraSelector by_model(std::string model) { return {.model = std::move(model)}; }
CameraSelector by_location(CameraLocation l) { return {.location = l}; }

std::vector<grasp::Result<std::size_t>> resolve(const std::vector<CameraDescriptor>& present,
                                                std::vector<CameraSelector> selectors) {
  std::vector<CameraRequest> requests;
  const char* names[] = {"camera effector", "camera shelf", "camera third"};
  for (std::size_t i = 0; i < selectors.size(); ++i) requests.push_back({names[i], selectors[i]});
  return resolve_cameras(present, requests);
}

}  // namespace

TEST(CameraSelection, ByIdPicksExactlyThatCamera) {
  const auto r = resolve({kPiCam, kWebcam}, {{.id = kWebcam.id}});
  ASSERT_TRUE(r[0].ok()) << r[0].error().message;
  EXPECT_EQ(*r[0], 1u);
}

TEST(CameraSelection, ByModelAndByIndexPickTheirCamera) {
  const auto r = resolve({kPiCam, kWebcam}, {by_model("imx219"), {.index = 1}});
  ASSERT_TRUE(r[0].ok() && r[1].ok());
  EXPECT_EQ(*r[0], 0u);
  EXPECT_EQ(*r[1], 1u);
}

TEST(CameraSelection, IndexCountsAmongTheCamerasTheOtherCriteriaMatch) {
  const auto r = resolve({kLaptopCam, kPiCam, kWebcam}, {{.location = CameraLocation::kExternal, .index = 1}});
  ASSERT_TRUE(r[0].ok()) << r[0].error().message;
  EXPECT_EQ(*r[0], 2u);
}

TEST(CameraSelection, ByLocationPicksTheOnlyCameraThere) {
  const auto r = resolve({kLaptopCam, kWebcam}, {by_location(CameraLocation::kFront)});
  ASSERT_TRUE(r[0].ok());
  EXPECT_EQ(*r[0], 0u);
}

// The shipped config: effector by model, shelf by location. The PiCam may report external too;
// the webcam is then the one the shelf's selector leaves once the effector has taken the PiCam.
TEST(CameraSelection, AnAmbiguousSelectorTakesTheCameraTheOthersLeave) {
  const auto r = resolve({kPiCam, kWebcam}, {by_model("imx219"), by_location(CameraLocation::kExternal)});
  ASSERT_TRUE(r[0].ok() && r[1].ok()) << (r[1].ok() ? "" : r[1].error().message);
  EXPECT_EQ(*r[0], 0u);
  EXPECT_EQ(*r[1], 1u);
  // Whichever order the manager lists them in.
  const auto swapped = resolve({kWebcam, kPiCam}, {by_model("imx219"), by_location(CameraLocation::kExternal)});
  ASSERT_TRUE(swapped[0].ok() && swapped[1].ok());
  EXPECT_EQ(*swapped[0], 1u);
  EXPECT_EQ(*swapped[1], 0u);
}

TEST(CameraSelection, AnEmptySelectorWithOneCameraTakesIt) {
  const auto r = resolve({kPiCam}, {{}});
  ASSERT_TRUE(r[0].ok());
  EXPECT_EQ(*r[0], 0u);
}

TEST(CameraSelection, TwoSelectorsOnTheSameDeviceAreBothRefusedNamingEachOther) {
  const auto r = resolve({kPiCam, kWebcam}, {by_model("imx219"), {.id = kPiCam.id}});
  ASSERT_FALSE(r[0].ok());
  ASSERT_FALSE(r[1].ok());
  EXPECT_EQ(r[0].error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(r[0].error().message,
            "camera effector: resolves to the same device as camera shelf, id '/base/soc/i2c0mux/i2c@1/imx219@10' "
            "(model 'imx219', location external); set camera_id, camera_model, camera_location or camera_index");
  EXPECT_EQ(r[1].error().message.rfind("camera shelf: resolves to the same device as camera effector, ", 0), 0u)
      << r[1].error().message;
}

// The bug the shipped config had: two empty selectors would both have taken cameras.front().
TEST(CameraSelection, TwoEmptySelectorsWithTwoCamerasAreAmbiguousNotTheFirstTwice) {
  const auto r = resolve({kPiCam, kWebcam}, {{}, {}});
  ASSERT_FALSE(r[0].ok());
  ASSERT_FALSE(r[1].ok());
  EXPECT_EQ(r[0].error().message,
            "camera effector: any camera is ambiguous: matches [0] /base/soc/i2c0mux/i2c@1/imx219@10, [1] "
            "/base/scb/pcie@7d500000/pci@0,0/usb@0,0-1.2:1.0-046d:094c; set camera_id, camera_model, camera_location "
            "or camera_index");
}

TEST(CameraSelection, TwoEmptySelectorsWithOneCameraAreRefusedAsTheSameDevice) {
  const auto r = resolve({kPiCam}, {{}, {}});
  ASSERT_FALSE(r[0].ok());
  ASSERT_FALSE(r[1].ok());
  EXPECT_NE(r[1].error().message.find("resolves to the same device as camera effector"), std::string::npos);
}

TEST(CameraSelection, ASelectorLeftOnlyWithTakenCamerasSaysWhoTookThem) {
  const auto r =
      resolve({kPiCam, kWebcam}, {by_model("imx219"), {.id = kWebcam.id}, by_location(CameraLocation::kExternal)});
  ASSERT_TRUE(r[0].ok() && r[1].ok());
  ASSERT_FALSE(r[2].ok());
  EXPECT_EQ(r[2].error().message.rfind("camera third: location external matches only cameras other cameras select", 0),
            0u)
      << r[2].error().message;
}

TEST(CameraSelection, NotFoundListsTheCamerasPresent) {
  const auto r = resolve({kPiCam, kWebcam}, {by_model("ov5647")});
  ASSERT_FALSE(r[0].ok());
  EXPECT_EQ(r[0].error().code, ErrorCode::kNotFound);
  EXPECT_EQ(r[0].error().message,
            "camera effector: no camera matches model 'ov5647'; present: [0] id "
            "'/base/soc/i2c0mux/i2c@1/imx219@10' (model 'imx219', location external), [1] id "
            "'/base/scb/pcie@7d500000/pci@0,0/usb@0,0-1.2:1.0-046d:094c' (model 'Brio 100', location external)");
  const auto none = resolve({}, {{.id = "x"}});
  ASSERT_FALSE(none[0].ok());
  EXPECT_EQ(none[0].error().message, "camera effector: no camera matches id 'x'; no camera is present");
}

TEST(CameraSelection, AnIndexPastTheMatchesIsNotFound) {
  const auto r = resolve({kPiCam, kWebcam}, {{.model = "imx219", .index = 1}});
  ASSERT_FALSE(r[0].ok());
  EXPECT_EQ(r[0].error().code, ErrorCode::kNotFound);
  EXPECT_EQ(r[0].error().message.rfind("camera effector: no camera matches model 'imx219', index 1; present:", 0), 0u);
}

TEST(CameraSelection, CriteriaCombineSoAllMustHold) {
  const auto r = resolve({kPiCam, kLaptopCam}, {{.model = "imx219", .location = CameraLocation::kFront}});
  ASSERT_FALSE(r[0].ok());
  EXPECT_EQ(r[0].error().code, ErrorCode::kNotFound);
}

TEST(CameraSelection, StaticallyEqualSelectorsAreRefusedAtConfigTime) {
  EXPECT_TRUE(check_distinct_selectors(
                  {{"cameras.effector", by_model("imx219")}, {"cameras.shelf", by_location(CameraLocation::kExternal)}})
                  .ok());
  const auto same = check_distinct_selectors({{"cameras.effector", {}}, {"cameras.shelf", {}}});
  ASSERT_FALSE(same.ok());
  EXPECT_EQ(same.error().message,
            "cameras.shelf: selects the same camera as cameras.effector (any camera); set camera_id, camera_model, "
            "camera_location or camera_index");
  const auto same_id = check_distinct_selectors(
      {{"cameras.effector", {.id = kPiCam.id}}, {"cameras.shelf", {.id = kPiCam.id, .index = 0}}});
  ASSERT_FALSE(same_id.ok());
  EXPECT_NE(same_id.error().message.find("selects the same camera as cameras.effector"), std::string::npos);
}

TEST(CameraSelection, LocationNamesRoundTrip) {
  for (const auto l : {CameraLocation::kFront, CameraLocation::kBack, CameraLocation::kExternal}) {
    CameraLocation back{};
    ASSERT_TRUE(parse_camera_location(to_string(l), back));
    EXPECT_EQ(back, l);
  }
  CameraLocation out{};
  EXPECT_FALSE(parse_camera_location("left", out));
}
