// What `grasp-fw list-cameras` prints (camera_report.hpp), over cameras described by hand: the
// paper's PiCam v2 and USB webcam as libcamera would list them on a Pi 4B.
#include <gtest/gtest.h>

#include "grasp/app/camera_report.hpp"

using namespace grasp::app;
using namespace grasp::hal;

namespace {

const CameraDescriptor kPiCam{"/base/soc/i2c0mux/i2c@1/imx219@10",
                              "imx219",
                              CameraLocation::kExternal,
                              {{"YUV420", {{640, 480}, {1280, 720}, {1920, 1080}}, {64, 64}, {3280, 2464}}}};
const CameraDescriptor kWebcam{
    "/base/scb/pcie@7d500000/pci@0,0/usb@0,0-1.2:1.0-046d:094c",
    "Brio 100",
    CameraLocation::kExternal,
    {{"MJPEG", {{640, 480}, {1280, 720}}, {640, 480}, {1280, 720}}, {"YUYV", {{640, 480}}, {640, 480}, {640, 480}}}};

}  // namespace

TEST(CameraReport, ListsIdModelLocationSelectorAndFormatsOfEachCamera) {
  EXPECT_EQ(format_camera_list({kPiCam, kWebcam}, "v0.3.0"),
            "2 cameras (libcamera v0.3.0):\n"
            "[0] id: /base/soc/i2c0mux/i2c@1/imx219@10\n"
            "    model: imx219\n"
            "    location: external\n"
            "    select with: \"camera_model\": \"imx219\"\n"
            "    YUV420: 64x64 to 3280x2464; sizes 640x480, 1280x720, 1920x1080\n"
            "[1] id: /base/scb/pcie@7d500000/pci@0,0/usb@0,0-1.2:1.0-046d:094c\n"
            "    model: Brio 100\n"
            "    location: external\n"
            "    select with: \"camera_model\": \"Brio 100\"\n"
            "    MJPEG: 640x480 to 1280x720; sizes 640x480, 1280x720\n"
            "    YUYV: 640x480 to 640x480; sizes 640x480\n");
}

TEST(CameraReport, TwoCamerasOfOneModelAreToldApartByIdAndUnknownsAreSaid) {
  const CameraDescriptor a{"usb-a", "Webcam", std::nullopt, {}};
  const CameraDescriptor b{"usb-b", "Webcam", CameraLocation::kFront, {}};
  EXPECT_EQ(suggested_selector({a, b}, 0), "\"camera_id\": \"usb-a\"");
  const std::string text = format_camera_list({a, b}, "v0.0.3");
  EXPECT_NE(text.find("    location: unknown\n    select with: \"camera_id\": \"usb-a\"\n    (no video formats "
                      "reported)\n"),
            std::string::npos)
      << text;
}

TEST(CameraReport, NoCameraSaysSoAndWhatToCheck) {
  const std::string text = format_camera_list({}, "v0.0.3");
  EXPECT_EQ(text.rfind("no cameras found (libcamera v0.0.3, checked /dev/media* and /dev/video*)\n", 0), 0u) << text;
  EXPECT_NE(text.find("camera_auto_detect=1"), std::string::npos);
}
