// The harness's own check: a guest test that must fail (it asks uhid, which is not a video
// device, for V4L2 capabilities: a wrong ioctl). run_vm.sh has to turn that into a failing exit
// status, or a broken backend in the real guest tests could pass unnoticed. CTest runs this
// with WILL_FAIL.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <unistd.h>

TEST(HarnessCanary, AWrongIoctlIsAFailingTest) {
  const int fd = ::open("/dev/uhid", O_RDWR);
  ASSERT_GE(fd, 0);
  v4l2_capability cap{};
  EXPECT_EQ(::ioctl(fd, VIDIOC_QUERYCAP, &cap), 0) << "expected: this fails, and the harness reports it";
  ::close(fd);
}
