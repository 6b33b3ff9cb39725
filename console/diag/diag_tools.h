#pragma once
// pd-diag's tools; each takes the arguments after its name and returns the exit status
// (0 ok, 1 runtime failure, 2 usage error), printing its own messages.
#include <string>
#include <vector>

namespace pd::diag {

int can_tool(const std::vector<std::string>& args);
int wam_tool(const std::vector<std::string>& args);
int hid_tool(const std::vector<std::string>& args);
int camera_tool(const std::vector<std::string>& args);
int keygen_tool(const std::vector<std::string>& args);
int base_tool(const std::vector<std::string>& args);

constexpr const char* kCanUsage =
    "  can decode [--json]            candump log lines on stdin -> decoded puck traffic (from, to,\n"
    "                                 kind get/set/reply/position/torque, property, value); CAN FD\n"
    "                                 lines are shown as not puck traffic, DROPCOUNT and '#' lines\n"
    "                                 pass through\n"
    "  can dump --bus B [--duration S] [--count N] [--rcvbuf BYTES]\n"
    "                                 the bus's frames in candump -L format until S seconds or N\n"
    "                                 frames; on a sim bus, the simulated WAM being woken, configured\n"
    "                                 and held by the driver (what a healthy bus looks like); on a\n"
    "                                 real bus, the kernel's receive stamps and, as candump -d\n"
    "                                 does, a DROPCOUNT line where the kernel dropped frames;\n"
    "                                 --rcvbuf: the socket's receive queue (candump -r)\n"
    "  can send --bus B FRAME         one frame in cansend's syntax (123#11.22, 123#R, 123#R4,\n"
    "                                 1ABCDEF0#00, 123##1AABB for CAN FD); on a sim bus, prints the\n"
    "                                 replies in candump format\n";
constexpr const char* kWamUsage =
    "  wam probe --bus B [--json]     the nodes that answer (pucks 1-7, F/T 8, safety 10): id, role,\n"
    "                                 firmware VERS, STAT; wakes nothing\n"
    "  wam get --bus B ID PROP        one property by name (as the node's firmware numbers it)\n"
    "  wam set --bus B ID PROP VALUE  set, then read back; only what cannot move the arm or weaken\n"
    "                                 its safety: STAT 0/2, MODE idle, safety VL/TL above 0, IFAULT\n"
    "  (wam: --timeout MS waits this long for each answer, for a slow or loaded bus)\n";

constexpr const char* kHidUsage =
    "  hid list [--json]              HID devices: vendor:product, serial, path, usage page:usage, product\n"
    "  hid descriptor DEVICE|--file FILE [--json]\n"
    "                                 the report descriptor's items (offset, bytes, nesting) and the\n"
    "                                 fields found (report, bit offset, size, usages, ranges, unit);\n"
    "                                 FILE holds raw bytes or hex text\n"
    "  hid dump DEVICE [--count N] [--duration S] [--json] [--master [--master-config FILE]]\n"
    "                                 reports decoded through the device's descriptor, one a line;\n"
    "                                 --master: what the master driver makes of them (Phantom joints\n"
    "                                 and stylus pose, or a 6-DOF controller's mapped deflection)\n"
    "  hid record DEVICE --out FILE [--count N] [--duration S]\n"
    "                                 reports with their times and the descriptor, to replay later\n"
    "  hid replay FILE [--json] [--master [--master-config FILE]]\n"
    "                                 a recording decoded as dump decodes a live device\n"
    "  hid replay FILE --uhid [--speed X]\n"
    "                                 the recording as a virtual device (/dev/uhid, needs root or\n"
    "                                 access to it): other programs see the recorded device\n"
    "  DEVICE: a path (/dev/hidraw3), VVVV:PPPP or VVVV:PPPP:SERIAL\n";
constexpr const char* kCameraUsage =
    "  camera list [--json]           V4L2 capture devices: node, driver, card, bus, formats (and sim)\n"
    "  camera info DEVICE             capabilities, formats and frame sizes\n"
    "  camera grab DEVICE -n N --out DIR [--size WxH]\n"
    "                                 N frames as PNG files; DEVICE is /dev/videoN or sim\n"
    "  camera calibrate --pattern chessboard:COLSxROWS --square M --out cam.yml IMAGES...\n"
    "                                 intrinsics and distortion (OpenCV YAML), RMS and per-view errors\n"
    "  camera handeye POSES            T_elbow_camera from lines of arm and board poses\n"
    "                                 (x y z rx ry rz each: metres, rotation vector) and its residual\n"
    "  camera udev-rule DEVICE        a udev rule naming this USB camera /dev/pd-camera (group video)\n";
constexpr const char* kKeygenUsage =
    "  keygen BASE [--force] [--print]\n"
    "                                 a CURVE key pair for the link: BASE.key (secret, mode 0600) and\n"
    "                                 BASE.pub (give it to the other site); --print: the public key\n";
constexpr const char* kBaseUsage =
    "  base decode [--json] [--model M]\n"
    "                                 candump log lines of the Segway RMP's bus on stdin -> each message\n"
    "                                 in SI units (pitch deg, wheel m/s, battery V, commands); M: rmp50,\n"
    "                                 rmp100, rmp200 (default) or rmp400, whose scale factors apply\n";

}  // namespace pd::diag
